# promtool test rules deploy/prometheus/tests/dogserve-rules.test.yml
# Synthetic series in the shapes dogserve exports (docs/metrics.md), one case per alert.
rule_files:
  - ../rules/dogserve-recording.yml
  - ../rules/dogserve-alerts.yml
evaluation_interval: 30s

tests:
  # Half of all Baseline requests take longer than 100 ms: the latency SLO burns fast.
  - interval: 1m
    input_series:
      - series: 'dog_request_duration_seconds_bucket{job="dogserve",instance="a:9464",model="nuss_baseline",rpc="Baseline",stage="total",le="0.1"}'
        values: '0+30x60'
      - series: 'dog_request_duration_seconds_bucket{job="dogserve",instance="a:9464",model="nuss_baseline",rpc="Baseline",stage="total",le="+Inf"}'
        values: '0+60x60'
      - series: 'dog_request_duration_seconds_count{job="dogserve",instance="a:9464",model="nuss_baseline",rpc="Baseline",stage="total"}'
        values: '0+60x60'
    promql_expr_test:
      - expr: dog:request_latency_slo_violations:ratio_rate5m
        eval_time: 10m
        exp_samples:
          - labels: 'dog:request_latency_slo_violations:ratio_rate5m{job="dogserve"}'
            value: 0.5
      - expr: dog:request_duration_seconds:p50_5m
        eval_time: 10m
        exp_samples:
          - labels: 'dog:request_duration_seconds:p50_5m{job="dogserve",model="nuss_baseline",rpc="Baseline",stage="total"}'
            value: 0.1
    alert_rule_test:
      - eval_time: 1m
        alertname: DogserveLatencySLOFastBurn
        exp_alerts: []
      - eval_time: 10m
        alertname: DogserveLatencySLOFastBurn
        exp_alerts:
          - exp_labels: {job: dogserve, severity: page, slo: latency}
            exp_annotations:
              summary: "dogserve latency SLO burning fast (dogserve)"
              description: "More than 14.4 % of successful inference requests took over 100 ms in the last hour and the last 5 minutes; the 30-day error budget lasts about 2 days at this rate."
      - eval_time: 20m
        alertname: DogserveLatencySLOSlowBurn
        exp_alerts:
          - exp_labels: {job: dogserve, severity: ticket, slo: latency}
            exp_annotations:
              summary: "dogserve latency SLO burning (dogserve)"
              description: "More than 6 % of successful inference requests took over 100 ms in the last 6 hours and the last 30 minutes."

  # Every request is fast: no latency alert.
  - interval: 1m
    input_series:
      - series: 'dog_request_duration_seconds_bucket{job="dogserve",instance="a:9464",model="nuss_baseline",rpc="Baseline",stage="total",le="0.1"}'
        values: '0+60x60'
      - series: 'dog_request_duration_seconds_count{job="dogserve",instance="a:9464",model="nuss_baseline",rpc="Baseline",stage="total"}'
        values: '0+60x60'
    alert_rule_test:
      - eval_time: 30m
        alertname: DogserveLatencySLOFastBurn
        exp_alerts: []
      - eval_time: 30m
        alertname: DogserveLatencySLOSlowBurn
        exp_alerts: []

  # 10 % UNAVAILABLE on one replica: error budget burns and the error ratio alert fires;
  # the healthy replica does not appear.
  - interval: 1m
    input_series:
      - series: 'dog_requests_total{job="dogserve",instance="a:9464",model="nuss_baseline",rpc="Baseline",code="OK"}'
        values: '0+90x60'
      - series: 'dog_requests_total{job="dogserve",instance="a:9464",model="nuss_baseline",rpc="Baseline",code="UNAVAILABLE"}'
        values: '0+10x60'
      - series: 'dog_requests_total{job="dogserve",instance="b:9464",model="nuss_baseline",rpc="Baseline",code="OK"}'
        values: '0+100x60'
    promql_expr_test:
      - expr: dog:request_server_errors:ratio_rate5m
        eval_time: 10m
        exp_samples:
          - labels: 'dog:request_server_errors:ratio_rate5m{job="dogserve"}'
            value: 0.05
    alert_rule_test:
      - eval_time: 10m
        alertname: DogserveHighErrorRatio
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "a:9464", severity: warning}
            exp_annotations:
              summary: "dogserve a:9464 answers more than 5 % of requests with an error"
              description: "See the 'Errors by code' and 'Rejected by reason' panels; INVALID_ARGUMENT and NOT_FOUND point at clients, UNAVAILABLE at saturation or a missing model."
      - eval_time: 10m
        alertname: DogserveErrorBudgetFastBurn
        exp_alerts:
          - exp_labels: {job: dogserve, severity: page, slo: availability}
            exp_annotations:
              summary: "dogserve error budget burning fast (dogserve)"
              description: "More than 1.44 % of inference requests failed with a server-side code (INTERNAL, UNAVAILABLE, UNKNOWN, DEADLINE_EXCEEDED, DATA_LOSS) in the last hour and the last 5 minutes."
      - eval_time: 10m
        alertname: DogserveInternalErrors
        exp_alerts: []
      - eval_time: 10m
        alertname: DogserveErrorBudgetSlowBurn
        exp_alerts: []
      - eval_time: 20m
        alertname: DogserveErrorBudgetSlowBurn
        exp_alerts:
          - exp_labels: {job: dogserve, severity: ticket, slo: availability}
            exp_annotations:
              summary: "dogserve error budget burning (dogserve)"
              description: "More than 0.6 % of inference requests failed with a server-side code in the last 6 hours and the last 30 minutes."

  # Client errors (INVALID_ARGUMENT) do not burn the availability budget.
  - interval: 1m
    input_series:
      - series: 'dog_requests_total{job="dogserve",instance="a:9464",model="nuss_baseline",rpc="Baseline",code="OK"}'
        values: '0+90x60'
      - series: 'dog_requests_total{job="dogserve",instance="a:9464",model="nuss_baseline",rpc="Baseline",code="INVALID_ARGUMENT"}'
        values: '0+10x60'
    alert_rule_test:
      - eval_time: 30m
        alertname: DogserveErrorBudgetFastBurn
        exp_alerts: []

  # Queue nearly full for 2 minutes, then requests refused for queue_full.
  - interval: 1m
    input_series:
      - series: 'dog_queue_depth{job="dogserve",instance="a:9464"}'
        values: '0 10 50 60 60 64 64 64 64 64 64'
      - series: 'dog_queue_depth{job="dogserve",instance="b:9464"}'
        values: '0x10'
      - series: 'dog_rejected_requests_total{job="dogserve",instance="a:9464",reason="queue_full"}'
        values: '_ _ _ _ _ 0 5 10 15 20 25'
    alert_rule_test:
      - eval_time: 3m
        alertname: DogserveQueueSaturated
        exp_alerts: []
      - eval_time: 5m
        alertname: DogserveQueueSaturated
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "a:9464", severity: warning}
            exp_annotations:
              summary: "dogserve a:9464 work queue is nearly full"
              description: "At least 48 frames have been waiting for a worker for 2 minutes; requests beyond queue-size are refused with UNAVAILABLE. Add replicas or workers."
      - eval_time: 9m
        alertname: DogserveQueueFull
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "a:9464", severity: page}
            exp_annotations:
              summary: "dogserve a:9464 refuses requests: queue full"
              description: "Requests are answered UNAVAILABLE because the worker queue or a model's batching queue is full."

  # A replica stops answering scrapes; later no target at all.
  - interval: 1m
    input_series:
      - series: 'up{job="dogserve",instance="a:9464"}'
        values: '1 1 0 0 0 0'
    alert_rule_test:
      - eval_time: 2m
        alertname: DogserveDown
        exp_alerts: []
      - eval_time: 4m
        alertname: DogserveDown
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "a:9464", severity: page}
            exp_annotations:
              summary: "dogserve a:9464 is not scraped"
              description: "The metrics endpoint of this replica has not answered for a minute (process down, not started, or port blocked)."
  - interval: 1m
    input_series:
      - series: 'up{job="other",instance="x:1"}'
        values: '1x10'
    alert_rule_test:
      - eval_time: 10m
        alertname: DogserveAbsent
        exp_alerts:
          - exp_labels: {job: dogserve, severity: page}
            exp_annotations:
              summary: "No dogserve target is known to Prometheus"
              description: "Service discovery finds no dogserve replica (Deployment scaled to zero, ServiceMonitor or scrape config broken)."

  # Segment requests while no CNN is loaded; clients naming an unknown model.
  - interval: 1m
    input_series:
      - series: 'dog_rejected_requests_total{job="dogserve",instance="a:9464",reason="model_unavailable"}'
        values: '0+3x20'
      - series: 'dog_rejected_requests_total{job="dogserve",instance="a:9464",reason="unknown_model"}'
        values: '0+1x20'
      - series: 'dog_rejected_requests_total{job="dogserve",instance="a:9464",reason="invalid_grid"}'
        values: '0+1x20'
    alert_rule_test:
      - eval_time: 10m
        alertname: DogserveModelUnavailable
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "a:9464", severity: warning}
            exp_annotations:
              summary: "dogserve a:9464 has no model for a requested task"
              description: "Segment/Orient requests are refused with UNAVAILABLE because no loaded model serves the task (model not deployed, or failed to load)."
      - eval_time: 15m
        alertname: DogserveUnknownModelRequested
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "a:9464", severity: warning}
            exp_annotations:
              summary: "Clients of dogserve a:9464 ask for a model that is not loaded"
              description: "Requests name a model or version this replica does not serve (NOT_FOUND), e.g. clients rolled out before the model."

  # Model readiness: replica a serves alex_fcn32s; replica b failed to load it at start (its
  # failed-load counter appears at 1, no dog_model_loaded series); replica c serves it until the
  # version is unloaded at minute 10. Without traffic.
  - interval: 1m
    input_series:
      - series: 'dog_model_loads_total{job="dogserve",instance="a:9464",model="alex_fcn32s",result="ok"}'
        values: '1x40'
      - series: 'dog_model_loaded{job="dogserve",instance="a:9464",model="alex_fcn32s",version="1",backend="cpu",precision="fp32"}'
        values: '1x40'
      - series: 'dog_model_loads_total{job="dogserve",instance="b:9464",model="alex_fcn32s",result="failed"}'
        values: '1x40'
      - series: 'dog_model_loads_total{job="dogserve",instance="c:9464",model="alex_fcn32s",result="ok"}'
        values: '1x40'
      - series: 'dog_model_loaded{job="dogserve",instance="c:9464",model="alex_fcn32s",version="1",backend="cpu",precision="fp32"}'
        values: '1x9'
    promql_expr_test:
      - expr: dog:model_loaded:count
        eval_time: 5m
        exp_samples:
          - labels: 'dog:model_loaded:count{job="dogserve",instance="a:9464",model="alex_fcn32s"}'
            value: 1
          - labels: 'dog:model_loaded:count{job="dogserve",instance="c:9464",model="alex_fcn32s"}'
            value: 1
    alert_rule_test:
      - eval_time: 3m
        alertname: DogserveModelNotReady
        exp_alerts: []
      - eval_time: 6m
        alertname: DogserveModelNotReady
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "b:9464", model: alex_fcn32s, severity: page}
            exp_annotations:
              summary: "dogserve b:9464 does not serve model alex_fcn32s"
              description: "No version of the model is loaded (failed to load, or unloaded); its health name is NOT_SERVING and requests naming it get NOT_FOUND. See DogAdmin.ListLoaded for the reason and the server log."
      - eval_time: 20m
        alertname: DogserveModelNotReady
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "b:9464", model: alex_fcn32s, severity: page}
            exp_annotations:
              summary: "dogserve b:9464 does not serve model alex_fcn32s"
              description: "No version of the model is loaded (failed to load, or unloaded); its health name is NOT_SERVING and requests naming it get NOT_FOUND. See DogAdmin.ListLoaded for the reason and the server log."
          - exp_labels: {job: dogserve, instance: "c:9464", model: alex_fcn32s, severity: page}
            exp_annotations:
              summary: "dogserve c:9464 does not serve model alex_fcn32s"
              description: "No version of the model is loaded (failed to load, or unloaded); its health name is NOT_SERVING and requests naming it get NOT_FOUND. See DogAdmin.ListLoaded for the reason and the server log."
      # The first failure (a new counter series at 1) fires the load alert for 15 minutes.
      - eval_time: 5m
        alertname: DogserveModelLoadFailed
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "b:9464", model: alex_fcn32s, severity: warning}
            exp_annotations:
              summary: "dogserve b:9464 failed to load model alex_fcn32s"
              description: "A load or reload of the model failed (bad file, unsupported op, missing device, warm-up error). A reload failure leaves the previous version serving. DogAdmin.ListLoaded shows the reason."
      - eval_time: 30m
        alertname: DogserveModelLoadFailed
        exp_alerts: []

  # A failed reload while the old version keeps serving: load alert, no readiness alert.
  - interval: 1m
    input_series:
      - series: 'dog_model_loads_total{job="dogserve",instance="a:9464",model="vgg_fcn32s",result="ok"}'
        values: '1x60'
      - series: 'dog_model_loaded{job="dogserve",instance="a:9464",model="vgg_fcn32s",version="1",backend="cuda",precision="fp16"}'
        values: '1x60'
      - series: 'dog_model_loads_total{job="dogserve",instance="a:9464",model="vgg_fcn32s",result="failed"}'
        values: '1x30 2x30'
    alert_rule_test:
      - eval_time: 25m
        alertname: DogserveModelLoadFailed
        exp_alerts: []
      - eval_time: 35m
        alertname: DogserveModelLoadFailed
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "a:9464", model: vgg_fcn32s, severity: warning}
            exp_annotations:
              summary: "dogserve a:9464 failed to load model vgg_fcn32s"
              description: "A load or reload of the model failed (bad file, unsupported op, missing device, warm-up error). A reload failure leaves the previous version serving. DogAdmin.ListLoaded shows the reason."
      - eval_time: 35m
        alertname: DogserveModelNotReady
        exp_alerts: []

  # A model's batching queue stays nearly full; 2 % of requests expire in the model queue.
  - interval: 1m
    input_series:
      - series: 'dog_model_queue_depth{job="dogserve",instance="a:9464",model="alex_fcn32s"}'
        values: '0 20 50 60 64 64 64 64 64 64 64 64 64 64 64 64'
      - series: 'dog_model_queue_depth{job="dogserve",instance="a:9464",model="vgg_fcn32s"}'
        values: '0x15'
      - series: 'dog_requests_total{job="dogserve",instance="a:9464",model="alex_fcn32s",rpc="Segment",code="OK"}'
        values: '0+98x15'
      - series: 'dog_requests_total{job="dogserve",instance="a:9464",model="alex_fcn32s",rpc="Segment",code="DEADLINE_EXCEEDED"}'
        values: '0+2x15'
      - series: 'dog_expired_requests_total{job="dogserve",instance="a:9464",model="alex_fcn32s",queue="model"}'
        values: '0+2x15'
      - series: 'dog_expired_requests_total{job="dogserve",instance="a:9464",model="alex_fcn32s",queue="worker"}'
        values: '0x15'
      - series: 'dog_batch_size_sum{job="dogserve",instance="a:9464",model="alex_fcn32s"}'
        values: '0+100x15'
      - series: 'dog_batch_size_count{job="dogserve",instance="a:9464",model="alex_fcn32s"}'
        values: '0+25x15'
    promql_expr_test:
      - expr: dog:batch_size:mean5m
        eval_time: 10m
        exp_samples:
          - labels: 'dog:batch_size:mean5m{job="dogserve",model="alex_fcn32s"}'
            value: 4
      - expr: dog:expired_requests:rate5m{queue="model"}
        eval_time: 10m
        exp_samples:
          - labels: 'dog:expired_requests:rate5m{job="dogserve",model="alex_fcn32s",queue="model"}'
            value: 0.03333333333333333
    alert_rule_test:
      - eval_time: 3m
        alertname: DogserveModelQueueSaturated
        exp_alerts: []
      - eval_time: 5m
        alertname: DogserveModelQueueSaturated
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "a:9464", model: alex_fcn32s, severity: warning}
            exp_annotations:
              summary: "dogserve a:9464 batching queue of model alex_fcn32s is nearly full"
              description: "At least 48 frames have been waiting for the model's engine for 2 minutes; beyond the model's queue-size requests are refused with UNAVAILABLE. Add sessions, a larger max-batch, replicas or GPUs."
      - eval_time: 8m
        alertname: DogserveRequestsExpiring
        exp_alerts: []
      - eval_time: 15m
        alertname: DogserveRequestsExpiring
        exp_alerts:
          - exp_labels: {job: dogserve, instance: "a:9464", severity: warning}
            exp_annotations:
              summary: "dogserve a:9464 drops more than 1 % of requests as expired"
              description: "Requests waited in the worker or a model queue past their deadline and were answered DEADLINE_EXCEEDED without compute (see the 'Expired and stale frames' panel: queue=worker or queue=model). The replica is too slow for its clients' deadlines."
