# Evaluation workers. Each pod runs 4 simulations at once and asks for 4 cores, so the scheduler packs pods
# onto nodes without oversubscribing them; scale with `kubectl -n heredity scale deployment/heredity-worker
# --replicas=N` (the master picks new pods up through DNS). Change --concurrency and the cpu request
# together. A study keeps every run in flight and uses about 25 worker cores per run: the paper's study at
# --scale paper wants 128 of these pods for tree and L-system, 192 with the hybrid (docker/README.md).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: heredity-worker
  labels:
    app.kubernetes.io/name: heredity-worker
    app.kubernetes.io/part-of: heredity
spec:
  replicas: 4
  selector:
    matchLabels:
      app.kubernetes.io/name: heredity-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: heredity-worker
        app.kubernetes.io/part-of: heredity
      annotations:
        # For a Prometheus that discovers pods by annotation; docs/metrics.md lists the metrics.
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      # SIGTERM: the worker turns NOT_SERVING (readiness fails, DNS drops it), finishes what runs within
      # --grace-seconds, then exits; Kubernetes waits this long before SIGKILL.
      terminationGracePeriodSeconds: 660
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: worker
          image: heredity-worker:latest
          imagePullPolicy: IfNotPresent
          args:
            - serve
            - --listen
            - 0.0.0.0:50051
            - --concurrency
            - "4"
            - --grace-seconds
            - "600"
            # The shared token (a file, never the command line); the master sends the same one.
            - --token-file
            - /etc/heredity/token/token
            - --metrics
            - 0.0.0.0:9090
          env:
            - name: RUST_LOG
              value: info
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9090
              protocol: TCP
          resources:
            requests:
              cpu: "4"
              memory: 1Gi
            limits:
              cpu: "4"
              memory: 2Gi
          # The kubelet's native gRPC probe asks grpc.health.v1.Health (it sends no token and speaks no
          # TLS: the worker's health service answers without a token, and in the cluster the token, not
          # TLS, protects the port; see docker/README.md).
          readinessProbe:
            grpc:
              port: 50051
              service: heredity.v1.Worker
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            initialDelaySeconds: 10
            periodSeconds: 20
            timeoutSeconds: 5
            failureThreshold: 3
          volumeMounts:
            - name: token
              mountPath: /etc/heredity/token
              readOnly: true
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
      volumes:
        - name: token
          secret:
            secretName: heredity-token
            defaultMode: 0400
