# Grafana dashboard provisioning: loads every JSON file in the mounted dashboards folder
# (deploy/grafana/dashboards in docker/compose.yaml).
apiVersion: 1
providers:
  - name: dogserve
    folder: dogserve
    type: file
    disableDeletion: true
    allowUiUpdates: false
    updateIntervalSeconds: 30
    options:
      path: /var/lib/grafana/dashboards
      foldersFromFilesStructure: false
