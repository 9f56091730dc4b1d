# Voluntary disruptions (drains, upgrades) keep all but one replica.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: vantaged
spec:
  maxUnavailable: 1
  selector:
    matchLabels: {app.kubernetes.io/name: vantaged}
