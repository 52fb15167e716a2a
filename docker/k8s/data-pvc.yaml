# The master's databases. SQLite needs a file system with working locks: block storage (ReadWriteOnce:
# a cloud disk, a local volume), not NFS.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: heredity-data
  labels:
    app.kubernetes.io/part-of: heredity
spec:
  accessModes:
    - ReadWriteOnce
  resources:
    requests:
      storage: 5Gi
