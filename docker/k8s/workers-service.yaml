# Headless: no cluster IP, the DNS name resolves to every ready worker pod's address. The master's
# `--worker dns:///heredity-workers.heredity.svc.cluster.local:50051` re-resolves it, so scaling the
# Deployment adds or drops workers during a run.
apiVersion: v1
kind: Service
metadata:
  name: heredity-workers
  labels:
    app.kubernetes.io/name: heredity-worker
    app.kubernetes.io/part-of: heredity
spec:
  clusterIP: None
  # Only pods whose readiness probe passes are in DNS: a worker that is shutting down (NOT_SERVING) leaves.
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: heredity-worker
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
    - name: metrics
      port: 9090
      targetPort: metrics
      protocol: TCP
