# In: the API port from anywhere in the cluster (TLS; tokens decide who may
# do what), the plaintext health port only from the kubelet (node traffic
# is not subject to NetworkPolicy on most CNIs, so no rule is needed).
# Out: PostgreSQL and DNS only.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: vantaged
spec:
  podSelector:
    matchLabels: {app.kubernetes.io/name: vantaged}
  policyTypes: [Ingress, Egress]
  ingress:
    - ports:
        - {protocol: TCP, port: 50051}
  egress:
    - ports:
        - {protocol: TCP, port: 5432}
    - ports:
        - {protocol: UDP, port: 53}
        - {protocol: TCP, port: 53}
