# Joins the shards written by jobs/k8s/mc-job.yaml into /out/mc-study/merged
# (results.csv, results.parquet, summary.json, plots). Apply after that Job completes.
# Same image, user and volume as that Job (see its header).
apiVersion: batch/v1
kind: Job
metadata:
  name: twin-mc-merge
spec:
  template:
    spec:
      restartPolicy: Never
      securityContext: { runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, fsGroup: 10001 }
      containers:
        - name: twin
          image: twin:latest
          imagePullPolicy: IfNotPresent
          workingDir: /opt/twin
          command: ["/bin/sh", "-c"]
          args:
            - twin mc merge /out/mc-study/shard-* --out /out/mc-study/merged
          volumeMounts:
            - { name: out, mountPath: /out }
      volumes:
        - name: out
          persistentVolumeClaim: { claimName: twin-mc }
