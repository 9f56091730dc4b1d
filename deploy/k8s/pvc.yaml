# Scene payloads, shared by every replica: ReadWriteMany (NFS, CephFS,
# EFS, ...). The database lives in PostgreSQL, not here.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: vantage-data
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 200Gi
