# Headless Service: DNS returns every ready pod's address, so clients balance with gRPC's own
# round_robin policy (target dns:///dogserve.NAMESPACE.svc.cluster.local:50051) instead of one
# long-lived connection pinned to one pod by a ClusterIP.
apiVersion: v1
kind: Service
metadata:
  name: dogserve
  labels:
    app.kubernetes.io/name: dogserve
    app.kubernetes.io/component: server
spec:
  clusterIP: None
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: dogserve
    app.kubernetes.io/component: server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
    - name: metrics
      port: 9464
      targetPort: metrics
      protocol: TCP
