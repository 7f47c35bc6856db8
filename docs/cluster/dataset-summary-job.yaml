# After the Indexed Job of dataset-job.yaml has completed: rebuild
# summary.csv, summary.md and report.html from every record in OUTDIR,
# running no mesh. The pod fails (exit 1) when a mesh failed or has no
# record. See docs/cluster.md.
#
#   kubectl apply -f docs/cluster/dataset-summary-job.yaml
#   kubectl logs job/rbfskel-dataset-summary
apiVersion: batch/v1
kind: Job
metadata:
  name: rbfskel-dataset-summary
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: summary
          image: registry.example.org/rbfskel-xtask:latest
          command:
            - /usr/local/bin/xtask
            - dataset
            - /data/meshes
            - -o
            - /data/runs/today
            - --summary-only
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: rbfskel-data
