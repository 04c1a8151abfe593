# dogserve with Prometheus and Grafana on one host, from the repository root:
#   GRAFANA_ADMIN_PASSWORD=... docker compose -f docker/compose.yaml up --build
# gRPC localhost:50051, metrics localhost:9464/metrics, Prometheus localhost:9090 (rules and
# alerts of deploy/prometheus), Grafana localhost:3000 (dashboard "dogserve", anonymous viewers).
name: dogserve

services:
  dogserve:
    build:
      context: ..
      dockerfile: docker/Dockerfile.cpu
    image: dogserve:cpu
    ports:
      - "50051:50051"
      - "9464:9464"
    volumes:
      - ../configs/dogserve.yaml:/etc/dogserve/dogserve.yaml:ro
    # SIGTERM: shutdown-grace-s (1 s) then a drain of up to drain-timeout-s (10 s); compose waits
    # this long before SIGKILL.
    stop_signal: SIGTERM
    stop_grace_period: 15s
    read_only: true
    tmpfs:
      - /tmp
    cap_drop: [ALL]
    security_opt:
      - no-new-privileges:true
    restart: unless-stopped

  prometheus:
    image: prom/prometheus:v2.53.0
    command:
      - --config.file=/etc/prometheus/prometheus.yml
      - --storage.tsdb.path=/prometheus
      - --storage.tsdb.retention.time=15d
    volumes:
      - ../deploy/prometheus:/etc/prometheus:ro
      - prometheus-data:/prometheus
    ports:
      - "9090:9090"
    depends_on:
      - dogserve
    restart: unless-stopped

  grafana:
    image: grafana/grafana:11.1.0
    environment:
      GF_SECURITY_ADMIN_PASSWORD: ${GRAFANA_ADMIN_PASSWORD:?set GRAFANA_ADMIN_PASSWORD}
      GF_AUTH_ANONYMOUS_ENABLED: "true"
      GF_AUTH_ANONYMOUS_ORG_ROLE: Viewer
      GF_DASHBOARDS_DEFAULT_HOME_DASHBOARD_PATH: /var/lib/grafana/dashboards/dogserve.json
    volumes:
      - ../deploy/grafana/provisioning:/etc/grafana/provisioning:ro
      - ../deploy/grafana/dashboards:/var/lib/grafana/dashboards:ro
      - grafana-data:/var/lib/grafana
    ports:
      - "3000:3000"
    depends_on:
      - prometheus
    restart: unless-stopped

volumes:
  prometheus-data:
  grafana-data:
