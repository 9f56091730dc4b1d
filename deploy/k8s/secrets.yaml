# Placeholders: replace them before applying (or create them with
# `kubectl create secret generic vantage-store --from-literal=url=...` and
# `kubectl create secret tls vantage-tls --cert=... --key=...`;
# the tokens file holds lines of `vantaged hash-token PRINCIPAL ROLE`).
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
---
apiVersion: v1
kind: Secret
metadata:
  name: vantage-tokens
type: Opaque
stringData:
  # --tokens-file: one `principal role sha256:salt:hash` line per caller,
  # printed by `vantaged hash-token PRINCIPAL ROLE` (docs/security.md).
  tokens: "# CHANGE-ME: lines from vantaged hash-token"
