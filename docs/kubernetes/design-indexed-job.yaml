# One pod per shard of a mountsim design study (docs/scaling.md). The shard count, 64, is
# completions here and the N of --shard I/N below: change both together.
apiVersion: batch/v1
kind: Job
metadata:
  name: mountsim-design
spec:
  completionMode: Indexed
  completions: 64
  parallelism: 16
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: registry.example.com/mountsim:0.1.0
          command: ["/bin/sh", "-c"]
          args:
            - >
              mountsim design /study/scenes/design-standard.json --samples 100000 --quiet
              --shard "$((JOB_COMPLETION_INDEX + 1))/64"
              --candidates-out "/study/shards/shard-$((JOB_COMPLETION_INDEX + 1)).json"
          env:
            - name: RAYON_NUM_THREADS
              value: "4"
          resources:
            requests: { cpu: "4", memory: "2Gi" }
          volumeMounts:
            - { name: study, mountPath: /study }
      volumes:
        - name: study
          persistentVolumeClaim: { claimName: mountsim-study }
