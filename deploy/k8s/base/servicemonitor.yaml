# prometheus-operator: scrape every dogserve pod behind the headless Service on its metrics port.
apiVersion: monitoring.coreos.com/v1
kind: ServiceMonitor
metadata:
  name: dogserve
  labels:
    app.kubernetes.io/name: dogserve
    app.kubernetes.io/component: server
spec:
  jobLabel: app.kubernetes.io/name
  selector:
    matchLabels:
      app.kubernetes.io/name: dogserve
      app.kubernetes.io/component: server
  endpoints:
    - port: metrics
      path: /metrics
      interval: 15s
      scrapeTimeout: 10s
