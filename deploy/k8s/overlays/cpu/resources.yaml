# CPU replicas: the baseline and CPU (oneDNN) models; workers follow the CPU request.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: dogserve
spec:
  template:
    spec:
      containers:
        - name: dogserve
          resources:
            requests:
              cpu: "2"
              memory: 896Mi
            limits:
              memory: 2Gi
