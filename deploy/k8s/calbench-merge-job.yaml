# The merge of the shards of deploy/k8s/calbench-indexed-job.yaml (apply it
# once that Job is complete): checks the manifests and writes the outputs of
# the single-process run into /runs/scara/merged.
apiVersion: batch/v1
kind: Job
metadata:
  name: calbench-scara-merge
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.com/calbench:latest
          command: ["/bin/sh", "-c"]
          args: ["exec bench merge /runs/scara/shard-* --out /runs/scara/merged"]
          volumeMounts:
            - { name: runs, mountPath: /runs }
      volumes:
        - name: runs
          persistentVolumeClaim: { claimName: calbench-runs }
