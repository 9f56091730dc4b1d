# Placeholders: replace both before applying (or create them with
# `kubectl create secret generic vantage-store --from-literal=url=...` and
# `kubectl create secret tls vantage-tls --cert=... --key=...`).
apiVersion: v1
kind: Secret
metadata:
  name: vantage-store
type: Opaque
stringData:
  # Read by vantaged as --store (env VANTAGE_STORE).
  url: postgresql://vantage:CHANGE-ME@postgres.vantage.svc:5432/vantage?sslmode=require
---
apiVersion: v1
kind: Secret
metadata:
  name: vantage-tls
type: kubernetes.io/tls
stringData:
  tls.crt: "CHANGE-ME: PEM certificate chain of the Service name"
  tls.key: "CHANGE-ME: PEM private key"
