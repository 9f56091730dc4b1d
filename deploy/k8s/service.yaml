apiVersion: v1
kind: Service
metadata:
  name: vantaged
  labels: {app.kubernetes.io/name: vantaged}
spec:
  selector: {app.kubernetes.io/name: vantaged}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: grpc}
