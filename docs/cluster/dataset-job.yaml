# One shard of `xtask dataset` per index of a Kubernetes Indexed Job, all
# writing into one OUTDIR on a shared PersistentVolume (ReadWriteMany).
# See docs/cluster.md.
#
#   kubectl apply -f docs/cluster/dataset-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/rbfskel-dataset
#   kubectl apply -f docs/cluster/dataset-summary-job.yaml
#
# SHARDS below must equal spec.completions.
apiVersion: batch/v1
kind: Job
metadata:
  name: rbfskel-dataset
spec:
  completionMode: Indexed
  completions: 8            # N, the number of shards
  parallelism: 8            # how many run at once
  backoffLimitPerIndex: 2   # retries of one shard (Kubernetes >= 1.29; older: backoffLimit)
  podFailurePolicy:
    rules:
      # A pod lost to a drained or failed node does not use up a retry.
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          # Any image holding the binary of `cargo build --release -p xtask`
          # (it is self-contained: it runs itself for each mesh).
          image: registry.example.org/rbfskel-xtask:latest
          env:
            - name: SHARDS
              value: "8"
          command: ["/bin/sh", "-c"]
          args:
            - |
              # --resume always: a retried pod skips the meshes already done.
              # --jobs 1: one mesh at a time, so memory is one mesh's.
              /usr/local/bin/xtask dataset /data/meshes -o /data/runs/today \
                --shard "$JOB_COMPLETION_INDEX/$SHARDS" --resume --jobs 1 --timeout 3600
              rc=$?
              # 1: some meshes failed; they are rows of the summary and the
              # shard is finished (or the run itself failed: the summary
              # step reports the meshes without a record). Anything else
              # non-zero is retried.
              [ "$rc" -eq 1 ] && rc=0
              exit "$rc"
          resources:
            requests:
              cpu: "4"
              memory: 4Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: rbfskel-data
