# GPU replicas: one NVIDIA GPU each, on the GPU node pool.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: dogserve
spec:
  replicas: 1
  template:
    spec:
      nodeSelector:
        nvidia.com/gpu.present: "true"
      tolerations:
        - key: nvidia.com/gpu
          operator: Exists
          effect: NoSchedule
      containers:
        - name: dogserve
          env:
            - name: NVIDIA_DRIVER_CAPABILITIES
              value: compute,utility
          # Loading and warming every (model, batch size) on the GPU takes longer than on CPU.
          startupProbe:
            grpc:
              port: 50051
              service: dog.v1.DogInference
            periodSeconds: 5
            failureThreshold: 60
          resources:
            requests:
              cpu: "4"
              memory: 4Gi
              nvidia.com/gpu: 1
            limits:
              memory: 8Gi
              nvidia.com/gpu: 1
