# N identical vantaged replicas over the PostgreSQL store. Any replica
# claims any job (leases, fencing tokens), so replicas may be added,
# drained or killed at any time; a killed replica's jobs re-run elsewhere
# after --lease-seconds.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: vantaged
  labels: {app.kubernetes.io/name: vantaged}
spec:
  replicas: 3
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxUnavailable: 1, maxSurge: 1}
  selector:
    matchLabels: {app.kubernetes.io/name: vantaged}
  template:
    metadata:
      labels: {app.kubernetes.io/name: vantaged}
    spec:
      # --shutdown-grace-ms (10 s) plus time to re-queue running jobs and
      # close the store before the kubelet sends SIGKILL.
      terminationGracePeriodSeconds: 20
      automountServiceAccountToken: false
      # Pod Security Standards, "restricted" profile.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001     # the Dockerfile's `vantage` user
        runAsGroup: 10001
        fsGroup: 10001       # the shared volume is writable by that group
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: vantaged
          image: vantage:dev
          # The ENTRYPOINT sets --listen 0.0.0.0:50051 and --data-dir
          # /var/lib/vantage. TLS on the API port; the health service also
          # in plaintext on its own port, because Kubernetes gRPC probes
          # cannot speak TLS.
          args:
            - --workers=2
            - --lease-seconds=30
            - --shutdown-grace-ms=10000
            - --log-level=info
            - --tls-cert=/etc/vantage/tls/tls.crt
            - --tls-key=/etc/vantage/tls/tls.key
            # Bearer tokens with roles (docs/security.md): without them
            # vantaged refuses to serve beyond loopback.
            - --tokens-file=/etc/vantage/tokens/tokens
            - --health-listen=0.0.0.0:8081
          env:
            - name: VANTAGE_STORE
              valueFrom:
                secretKeyRef: {name: vantage-store, key: url}
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: health, containerPort: 8081}
          # The PostgreSQL store starts in seconds, but a migration on a
          # large database may take minutes: liveness waits for startup.
          startupProbe:
            grpc: {port: 8081}
            periodSeconds: 5
            failureThreshold: 120
          readinessProbe:
            grpc: {port: 8081}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 8081}
            periodSeconds: 10
            failureThreshold: 6
          resources:
            requests: {cpu: "2", memory: 2Gi, ephemeral-storage: 1Gi}
            limits: {cpu: "4", memory: 8Gi, ephemeral-storage: 4Gi}
          securityContext:
            runAsNonRoot: true
            runAsUser: 10001
            allowPrivilegeEscalation: false
            privileged: false
            readOnlyRootFilesystem: true
            capabilities: {drop: ["ALL"]}
            seccompProfile: {type: RuntimeDefault}
          volumeMounts:
            - {name: data, mountPath: /var/lib/vantage}
            # The root file system is read-only; SQLite/libraries' temp
            # files go to /tmp.
            - {name: tmp, mountPath: /tmp}
            - {name: tls, mountPath: /etc/vantage/tls, readOnly: true}
            - {name: tokens, mountPath: /etc/vantage/tokens, readOnly: true}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: vantage-data}
        - name: tmp
          emptyDir: {sizeLimit: 1Gi}
        - name: tls
          secret:
            secretName: vantage-tls
            defaultMode: 0440
        - name: tokens
          secret:
            secretName: vantage-tokens
            defaultMode: 0440
