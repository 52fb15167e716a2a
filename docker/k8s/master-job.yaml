# The master: runs the study (every arm of experiments/paper-study.toml, one database per arm, then the
# report) into the PersistentVolumeClaim, sending evaluations to the workers behind the headless Service.
# A master that dies is restarted and continues exactly where it stopped (the databases are those of an
# uninterrupted study), so a retried Job is safe. For one experiment instead, use
#   args: [run, --config, /opt/heredity/experiments/paper-tree.toml, --db, /data/paper-tree.sqlite, ...]
apiVersion: batch/v1
kind: Job
metadata:
  name: heredity-master
  labels:
    app.kubernetes.io/name: heredity-master
    app.kubernetes.io/part-of: heredity
spec:
  backoffLimit: 6
  template:
    metadata:
      labels:
        app.kubernetes.io/name: heredity-master
        app.kubernetes.io/part-of: heredity
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      restartPolicy: OnFailure
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: master
          image: heredity-master:latest
          imagePullPolicy: IfNotPresent
          workingDir: /data
          args:
            - study
            - --config
            - /opt/heredity/experiments/paper-study.toml
            - --out
            - /data/study
            - --scale
            - small
            - --worker
            - dns:///heredity-workers.heredity.svc.cluster.local:50051
            - --token-file
            - /etc/heredity/token/token
            - --metrics
            - 0.0.0.0:9090
            # Serve the final counts for a minute after the study, for the last scrape.
            - --metrics-hold
            - "60"
          env:
            - name: RUST_LOG
              value: info
          ports:
            - name: metrics
              containerPort: 9090
              protocol: TCP
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: data
              mountPath: /data
            - name: token
              mountPath: /etc/heredity/token
              readOnly: true
            # SQLite's temporary files (large sorts) on a read-only root file system.
            - name: tmp
              mountPath: /tmp
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: heredity-data
        - name: token
          secret:
            secretName: heredity-token
            defaultMode: 0400
        - name: tmp
          emptyDir: {}
