# One vantaged with the embedded SQLite store on a persistent volume.
# SQLite means one replica (ReadWriteOnce volume, Recreate strategy); several
# replicas sharing one queue come with the PostgreSQL store (docs/storage.md).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: vantage-data
spec:
  accessModes: ["ReadWriteOnce"]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: vantaged
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels: {app: vantaged}
  template:
    metadata:
      labels: {app: vantaged}
    spec:
      terminationGracePeriodSeconds: 20
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      containers:
        - name: vantaged
          image: vantage:dev
          args: ["--workers", "2", "--lease-seconds", "30"]
          ports:
            - {name: grpc, containerPort: 50051}
          # Start-up may run PRAGMA quick_check after an unclean stop, which on
          # a large database takes minutes: the liveness probe waits for the
          # startup probe (up to 30 min) instead of killing the pod mid-check.
          startupProbe:
            grpc: {port: 50051}
            periodSeconds: 5
            failureThreshold: 360
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            failureThreshold: 6
          resources:
            requests: {cpu: "2", memory: 2Gi}
            limits: {memory: 8Gi}
          volumeMounts:
            - {name: data, mountPath: /var/lib/vantage}
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: vantage-data
---
apiVersion: v1
kind: Service
metadata:
  name: vantaged
spec:
  selector: {app: vantaged}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
