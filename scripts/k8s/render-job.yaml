# A caustic render as N sample shards on Kubernetes (docs/distributed.md):
#
#   kubectl apply -f scripts/k8s/render-job.yaml
#
# - `caustic-parts`, a ReadWriteMany volume for the scene, the parts and
#   the result (any RWX storage class: NFS, CephFS, EFS, Filestore...);
#   copy the scene into it first (the Job expects /work/scene/SCENE).
# - `caustic-shards`, an Indexed Job: pod I renders `--shard I/N` with
#   JOB_COMPLETION_INDEX as I, checkpointing every pass and resuming, so a
#   pod that is evicted or whose node dies loses at most one pass when its
#   index is retried (backoffLimitPerIndex). It marks a finished shard with
#   a `.done` file.
# - `caustic-merge`, a Job whose init container waits until every shard is
#   done; `caustic merge` then checks the parts belong together and writes
#   the image, bit for bit the one-machine render's.
#
# N is `completions` and the `N` variable of both Jobs: keep them equal.
# The image is built from this repository (scripts/k8s/Dockerfile).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: caustic-parts
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: caustic-shards
  labels:
    app.kubernetes.io/name: caustic
    app.kubernetes.io/component: shard
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  # Retry a failed index (a killed pod) up to 3 times, each from its
  # checkpoint, without failing the other indices.
  backoffLimitPerIndex: 3
  maxFailedIndexes: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: caustic
        app.kubernetes.io/component: shard
    spec:
      restartPolicy: Never
      containers:
        - name: render
          image: caustic:latest
          env:
            - name: N
              value: "8"
            - name: SCENE
              value: /work/scene/cornell-box/cornell-box.xml
            - name: RENDER_ARGS
              value: "--spp 4096"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              set -e;
              i=$JOB_COMPLETION_INDEX;
              mkdir -p /work/parts;
              caustic render "$SCENE" --shard "$i/$N" $RENDER_ARGS
              --out "/work/parts/shard-$i-of-$N.exr"
              --checkpoint "/work/parts/checkpoint-$i-of-$N.exr" --resume;
              touch "/work/parts/shard-$i-of-$N.done"
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: work
              mountPath: /work
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: caustic-parts
---
apiVersion: batch/v1
kind: Job
metadata:
  name: caustic-merge
  labels:
    app.kubernetes.io/name: caustic
    app.kubernetes.io/component: merge
spec:
  backoffLimit: 2
  template:
    metadata:
      labels:
        app.kubernetes.io/name: caustic
        app.kubernetes.io/component: merge
    spec:
      restartPolicy: Never
      initContainers:
        - name: wait-for-shards
          image: caustic:latest
          env:
            - name: N
              value: "8"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              while true; do
              n=0; for f in /work/parts/shard-*-of-$N.done; do [ -e "$f" ] && n=$((n + 1)); done;
              [ "$n" -ge "$N" ] && exit 0;
              echo "$n of $N shards done"; sleep 10;
              done
          volumeMounts:
            - name: work
              mountPath: /work
      containers:
        - name: merge
          image: caustic:latest
          env:
            - name: N
              value: "8"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              set -e;
              parts="";
              i=0; while [ "$i" -lt "$N" ]; do parts="$parts /work/parts/shard-$i-of-$N.exr"; i=$((i + 1)); done;
              caustic merge $parts --out /work/result/render.png
          resources:
            requests:
              cpu: "1"
              memory: 4Gi
          volumeMounts:
            - name: work
              mountPath: /work
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: caustic-parts
