# A twin Monte-Carlo study as a Kubernetes Indexed Job: pod k (JOB_COMPLETION_INDEX) of
# `completions` runs shard k/N into its own folder on a shared volume; then the merge Job
# below joins the shards:
#
#   kubectl apply -f jobs/k8s/mc-job.yaml          # the shards (twin-mc)
#   kubectl wait --for=condition=complete job/twin-mc --timeout=4h
#   kubectl apply -f jobs/k8s/mc-merge-job.yaml    # the merge (twin-mc-merge)
#
# The image is the repository's Containerfile (jobs/CONTAINER.md: build, push, and set
# `image:` below to REGISTRY/twin:VERSION): `twin` on PATH, scenes/ and robots/ in
# /opt/twin (its WORKDIR), user 10001. The PVC `twin-mc` must be ReadWriteMany so every pod
# sees /out; fsGroup makes it writable for that user. N in --shard must equal
# `completions`. A pod that is retried resumes its shard (--resume) without redoing
# finished runs.
apiVersion: batch/v1
kind: Job
metadata:
  name: twin-mc
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      securityContext: { runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, fsGroup: 10001 }
      containers:
        - name: twin
          image: twin:latest
          imagePullPolicy: IfNotPresent
          workingDir: /opt/twin
          env:
            - name: RAYON_NUM_THREADS
              value: "2"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              twin mc scenes/suitcase.toml --runs 100 --seed 1
              --vary sensors.imu.accel_noise_density_mps2_rthz=0.001..0.04
              --vary twin.trigger_jitter_s=0,1e-4
              --shard "${JOB_COMPLETION_INDEX}/8"
              --out "/out/mc-study/shard-${JOB_COMPLETION_INDEX}"
              --resume --quiet
          resources:
            requests: { cpu: "2", memory: 1Gi }
            limits: { cpu: "2", memory: 2Gi }
          volumeMounts:
            - { name: out, mountPath: /out }
      volumes:
        - name: out
          persistentVolumeClaim: { claimName: twin-mc }
