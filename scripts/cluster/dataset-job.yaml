# The dataset as a Kubernetes indexed Job: the same shard contract as the Slurm job array
# (README, "Scaling out: shards on a cluster"; scripts/cluster/slurm-dataset.sh runs that one).
#
# Pod K of 16 computes `--shard K/16` of the grid (K = $JOB_COMPLETION_INDEX, which the Job
# controller sets in every pod of an Indexed Job) into /data/shards/partK.csv on a shared
# volume. `--resume` makes a restarted container, or a new pod for the same index (an eviction,
# a lost node), continue its own shard from the rows already on the volume, to the same bytes.
# A second Job merges the shards once every index has completed:
#
#   kubectl apply -f scripts/cluster/dataset-job.yaml -l step=dataset
#   kubectl wait --for=condition=complete job/elastoss-dataset --timeout=2h
#   kubectl apply -f scripts/cluster/dataset-job.yaml -l step=merge
#   kubectl wait --for=condition=complete job/elastoss-merge --timeout=10m
#
# The result is /data/paper.csv (with its sidecar paper.csv.json) on the volume. `merge` refuses
# a missing, repeated or mismatched shard, so a merge started too early fails rather than
# writing a partial grid.
#
# To change the shard count, change `completions`, `parallelism` and the `/16` together. The
# image is not provided by this project: any image with the release binary on its PATH, e.g.
#   FROM debian:bookworm-slim
#   COPY target/release/elastoss /usr/local/bin/elastoss
# The volume must be shared by every pod (ReadWriteMany; e.g. an NFS or CephFS storage class).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: elastoss-data
  labels:
    app: elastoss
    step: dataset
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 1Gi # the full 6^6 grid is about 15 MB
---
apiVersion: batch/v1
kind: Job
metadata:
  name: elastoss-dataset
  labels:
    app: elastoss
    step: dataset
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimit: 32 # retries over all indexes; each retry resumes its shard
  template:
    metadata:
      labels:
        app: elastoss
    spec:
      # OnFailure restarts the container in the same pod, on the same volume: --resume continues.
      restartPolicy: OnFailure
      containers:
        - name: dataset
          image: elastoss:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              mkdir -p /data/shards &&
              exec elastoss dataset
              --out /data/shards/part$JOB_COMPLETION_INDEX.csv
              --shard $JOB_COMPLETION_INDEX/16
              --threads 4 --resume
          resources:
            requests:
              cpu: "4"
            limits:
              cpu: "4"
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: elastoss-data
---
apiVersion: batch/v1
kind: Job
metadata:
  name: elastoss-merge
  labels:
    app: elastoss
    step: merge
spec:
  backoffLimit: 2
  template:
    metadata:
      labels:
        app: elastoss
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: elastoss:latest
          command: ["/bin/sh", "-c"]
          # part*.csv matches the shards, not their .csv.json sidecars or .csv.partial files.
          args:
            - exec elastoss merge --out /data/paper.csv /data/shards/part*.csv
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: elastoss-data
