# Joins the shards written by jobs/k8s/mc-job.yaml into /out/mc-study/merged
# (results.csv, results.parquet, summary.json, plots). Apply after that Job completes.
apiVersion: batch/v1
kind: Job
metadata:
  name: twin-mc-merge
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: twin
          image: twin:latest
          workingDir: /work
          command: ["/bin/sh", "-c"]
          args:
            - twin mc merge /out/mc-study/shard-* --out /out/mc-study/merged
          volumeMounts:
            - { name: out, mountPath: /out }
      volumes:
        - name: out
          persistentVolumeClaim: { claimName: twin-mc }
