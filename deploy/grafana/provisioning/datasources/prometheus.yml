# Grafana data source provisioning: the Prometheus of docker/compose.yaml. In a cluster, point
# url at the cluster's Prometheus (for example the prometheus-operator's service).
apiVersion: 1
datasources:
  - name: Prometheus
    uid: prometheus
    type: prometheus
    access: proxy
    url: http://prometheus:9090
    isDefault: true
    jsonData:
      timeInterval: 5s
