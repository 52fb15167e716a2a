# Everything heredity runs in one namespace; the master finds the workers at
# heredity-workers.heredity.svc.cluster.local (change both if you change the namespace).
apiVersion: v1
kind: Namespace
metadata:
  name: heredity
  labels:
    app.kubernetes.io/part-of: heredity
