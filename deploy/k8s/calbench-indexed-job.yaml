# A calbench run as a Kubernetes Indexed Job (a documented recipe; not run
# by the tests). Every pod is one shard: `bench run` reads
# JOB_COMPLETION_INDEX and takes the shard count from --shards, which must
# equal `completions`. The shards write into a shared volume; once the Job
# has succeeded, run the merge (the second manifest below, or by hand:
# `bench merge /runs/scara/shard-* --out /runs/scara/merged`).
#
#   kubectl apply -f deploy/k8s/calbench-indexed-job.yaml
#   kubectl wait --for=condition=complete job/calbench-scara --timeout=1h
#   kubectl apply -f deploy/k8s/calbench-merge-job.yaml
#
# The image is any image with the `bench` binary (`cargo install --path .`)
# and the scenario files; `calbench-runs` is a ReadWriteMany claim.
apiVersion: batch/v1
kind: Job
metadata:
  name: calbench-scara
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2     # a crashed shard is re-run alone
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: registry.example.com/calbench:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec bench run /scenarios/scara.toml --robots 8 --shards 4
              --threads 1 --quiet --resume
              --out /runs/scara/shard-$JOB_COMPLETION_INDEX
          resources:
            requests: { cpu: "1", memory: 256Mi }
          volumeMounts:
            - { name: runs, mountPath: /runs }
      volumes:
        - name: runs
          persistentVolumeClaim: { claimName: calbench-runs }
