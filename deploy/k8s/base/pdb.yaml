# Voluntary disruptions (node drains, upgrades) take down at most one replica at a time.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: dogserve
  labels:
    app.kubernetes.io/name: dogserve
    app.kubernetes.io/component: server
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: dogserve
      app.kubernetes.io/component: server
