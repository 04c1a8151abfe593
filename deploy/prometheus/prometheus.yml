# Prometheus configuration for dogserve (used by docker/compose.yaml; in Kubernetes the
# ServiceMonitor in deploy/k8s/base does the scraping and these rule files are loaded by the
# operator or mounted the same way).
global:
  scrape_interval: 15s
  evaluation_interval: 15s
  external_labels:
    service: dogserve

rule_files:
  - rules/dogserve-recording.yml
  - rules/dogserve-alerts.yml

scrape_configs:
  # Every dogserve replica exports its own /metrics on the metrics port (default 9464); the
  # rules and the dashboard aggregate over instances of job="dogserve".
  - job_name: dogserve
    metrics_path: /metrics
    scrape_interval: 5s
    scrape_timeout: 4s
    static_configs:
      - targets: ["dogserve:9464"]
  # Several replicas on one host (docker compose --scale, or a static fleet of vehicles and
  # workstations): list them here, or use file_sd_configs with a targets file.
  - job_name: prometheus
    static_configs:
      - targets: ["localhost:9090"]
