# Scales on queue depth: dog_queue_depth (frames waiting for a worker) averaged over the pods,
# served as a Pods metric by a custom-metrics adapter (deploy/k8s/prometheus-adapter-rules.yaml).
# Target 8 waiting frames per pod: well below queue-size (64), where requests are refused.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: dogserve
  labels:
    app.kubernetes.io/name: dogserve
    app.kubernetes.io/component: server
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: dogserve
  minReplicas: 2
  maxReplicas: 8
  metrics:
    - type: Pods
      pods:
        metric:
          name: dog_queue_depth
        target:
          type: AverageValue
          averageValue: "8"
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 30
      policies:
        - type: Pods
          value: 2
          periodSeconds: 60
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 120
