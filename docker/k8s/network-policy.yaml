# Only the master may call the workers' gRPC port; the metrics port stays open to the cluster (a
# Prometheus in another namespace). The kubelet's probes are not subject to NetworkPolicy.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: heredity-worker
  labels:
    app.kubernetes.io/part-of: heredity
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: heredity-worker
  policyTypes:
    - Ingress
  ingress:
    - from:
        - podSelector:
            matchLabels:
              app.kubernetes.io/name: heredity-master
      ports:
        - port: 50051
          protocol: TCP
    - ports:
        - port: 9090
          protocol: TCP
