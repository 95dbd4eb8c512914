# The merge of the 64 shards written by design-indexed-job.yaml and the finish
# (docs/scaling.md), on the same volume. Create it once that Job is complete.
apiVersion: batch/v1
kind: Job
metadata:
  name: mountsim-finish
spec:
  completions: 1
  parallelism: 1
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: finish
          image: registry.example.com/mountsim:0.1.0
          command: ["/bin/sh", "-c"]
          args:
            - >
              cd /study &&
              mountsim merge $(seq -f "shards/shard-%g.json" 1 64) --out shards/merged.json &&
              mountsim design scenes/design-standard.json --samples 100000 --quiet
              --candidates shards/merged.json --out designed.json --plot designed.png
              --json > report.json.partial &&
              mv report.json.partial report.json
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
