# Alert rules for dogserve. Burn-rate alerts follow the multi-window, multi-burn-rate scheme
# (fast burn: 2 % of a 30-day error budget in 1 h, confirmed over 5 min; slow burn: 5 % in 6 h,
# confirmed over 30 min). SLOs: see dogserve-recording.yml. Thresholds that depend on the
# server's configuration (queue-size) are stated where they are used.
groups:
  - name: dogserve.alerts
    rules:
      # --- latency SLO: 99 % of requests <= 100 ms (error budget 1 %) ---
      - alert: DogserveLatencySLOFastBurn
        expr: |
          dog:request_latency_slo_violations:ratio_rate1h > (14.4 * 0.01)
            and dog:request_latency_slo_violations:ratio_rate5m > (14.4 * 0.01)
        for: 2m
        labels:
          severity: page
          slo: latency
        annotations:
          summary: "dogserve latency SLO burning fast ({{ $labels.job }})"
          description: "More than 14.4 % of successful inference requests took over 100 ms in the last hour and the last 5 minutes; the 30-day error budget lasts about 2 days at this rate."
      - alert: DogserveLatencySLOSlowBurn
        expr: |
          dog:request_latency_slo_violations:ratio_rate6h > (6 * 0.01)
            and dog:request_latency_slo_violations:ratio_rate30m > (6 * 0.01)
        for: 15m
        labels:
          severity: ticket
          slo: latency
        annotations:
          summary: "dogserve latency SLO burning ({{ $labels.job }})"
          description: "More than 6 % of successful inference requests took over 100 ms in the last 6 hours and the last 30 minutes."

      # --- availability SLO: 99.9 % without server-side error (error budget 0.1 %) ---
      - alert: DogserveErrorBudgetFastBurn
        expr: |
          dog:request_server_errors:ratio_rate1h > (14.4 * 0.001)
            and dog:request_server_errors:ratio_rate5m > (14.4 * 0.001)
        for: 2m
        labels:
          severity: page
          slo: availability
        annotations:
          summary: "dogserve error budget burning fast ({{ $labels.job }})"
          description: "More than 1.44 % of inference requests failed with a server-side code (INTERNAL, UNAVAILABLE, UNKNOWN, DEADLINE_EXCEEDED, DATA_LOSS) in the last hour and the last 5 minutes."
      - alert: DogserveErrorBudgetSlowBurn
        expr: |
          dog:request_server_errors:ratio_rate6h > (6 * 0.001)
            and dog:request_server_errors:ratio_rate30m > (6 * 0.001)
        for: 15m
        labels:
          severity: ticket
          slo: availability
        annotations:
          summary: "dogserve error budget burning ({{ $labels.job }})"
          description: "More than 0.6 % of inference requests failed with a server-side code in the last 6 hours and the last 30 minutes."

      # --- error ratio (plain threshold, per replica: finds the one bad instance) ---
      - alert: DogserveHighErrorRatio
        expr: |
          (
            sum by (job, instance) (rate(dog_requests_total{code!="OK"}[5m]))
              / sum by (job, instance) (rate(dog_requests_total[5m]))
          ) > 0.05
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "dogserve {{ $labels.instance }} answers more than 5 % of requests with an error"
          description: "See the 'Errors by code' and 'Rejected by reason' panels; INVALID_ARGUMENT and NOT_FOUND point at clients, UNAVAILABLE at saturation or a missing model."
      - alert: DogserveInternalErrors
        expr: sum by (job, instance) (rate(dog_requests_total{code="INTERNAL"}[5m])) > 0
        for: 1m
        labels:
          severity: warning
        annotations:
          summary: "dogserve {{ $labels.instance }} reports INTERNAL errors (a server bug)"
          description: "INTERNAL is only returned for states that should not happen; collect the server log."

      # --- saturation ---
      # The server exports queue depths but not their capacities (queue-size is configuration,
      # not a metric), so these are fixed thresholds: 48 = 75 % of the default queue-size (64)
      # and of the default model-defaults.queue-size (64), configs/dogserve.yaml. Change both
      # together.
      - alert: DogserveQueueSaturated
        expr: max by (job, instance) (dog_queue_depth) >= 48
        for: 2m
        labels:
          severity: warning
        annotations:
          summary: "dogserve {{ $labels.instance }} work queue is nearly full"
          description: "At least 48 frames have been waiting for a worker for 2 minutes; requests beyond queue-size are refused with UNAVAILABLE. Add replicas or workers."
      - alert: DogserveModelQueueSaturated
        expr: max by (job, instance, model) (dog_model_queue_depth) >= 48
        for: 2m
        labels:
          severity: warning
        annotations:
          summary: "dogserve {{ $labels.instance }} batching queue of model {{ $labels.model }} is nearly full"
          description: "At least 48 frames have been waiting for the model's engine for 2 minutes; beyond the model's queue-size requests are refused with UNAVAILABLE. Add sessions, a larger max-batch, replicas or GPUs."
      - alert: DogserveQueueFull
        expr: sum by (job, instance) (rate(dog_rejected_requests_total{reason="queue_full"}[5m])) > 0
        for: 1m
        labels:
          severity: page
        annotations:
          summary: "dogserve {{ $labels.instance }} refuses requests: queue full"
          description: "Requests are answered UNAVAILABLE because the worker queue or a model's batching queue is full."
      - alert: DogserveRequestsExpiring
        expr: |
          (
            sum by (job, instance) (rate(dog_expired_requests_total[5m]))
              / sum by (job, instance) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream"}[5m]))
          ) > 0.01
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "dogserve {{ $labels.instance }} drops more than 1 % of requests as expired"
          description: "Requests waited in the worker or a model queue past their deadline and were answered DEADLINE_EXCEEDED without compute (see the 'Expired and stale frames' panel: queue=worker or queue=model). The replica is too slow for its clients' deadlines."

      # --- server and model readiness ---
      - alert: DogserveDown
        expr: up{job="dogserve"} == 0
        for: 1m
        labels:
          severity: page
        annotations:
          summary: "dogserve {{ $labels.instance }} is not scraped"
          description: "The metrics endpoint of this replica has not answered for a minute (process down, not started, or port blocked)."
      - alert: DogserveAbsent
        expr: absent(up{job="dogserve"})
        for: 5m
        labels:
          severity: page
        annotations:
          summary: "No dogserve target is known to Prometheus"
          description: "Service discovery finds no dogserve replica (Deployment scaled to zero, ServiceMonitor or scrape config broken)."
      # Readiness from the model metrics: a model this replica tried to load (at start, through
      # DogAdmin or on SIGHUP: it has dog_model_loads_total series) but serves no version of
      # (no dog_model_loaded series). Optional models that are absent are never tried and never
      # alert. A deliberate DogAdmin.UnloadModel also fires it until the model is loaded again.
      - alert: DogserveModelNotReady
        expr: |
          group by (job, instance, model) (dog_model_loads_total)
            unless on (job, instance, model) (dog_model_loaded == 1)
        for: 5m
        labels:
          severity: page
        annotations:
          summary: "dogserve {{ $labels.instance }} does not serve model {{ $labels.model }}"
          description: "No version of the model is loaded (failed to load, or unloaded); its health name is NOT_SERVING and requests naming it get NOT_FOUND. See DogAdmin.ListLoaded for the reason and the server log."
      # A load attempt failed in the last 15 minutes (also a failed reload while the old version
      # keeps serving). The second operand catches the first failure of a model, whose counter
      # series starts at 1 and has no increase.
      - alert: DogserveModelLoadFailed
        expr: |
          sum by (job, instance, model) (increase(dog_model_loads_total{result="failed"}[15m])) > 0
            or
          group by (job, instance, model) (dog_model_loads_total{result="failed"} unless dog_model_loads_total{result="failed"} offset 15m)
        labels:
          severity: warning
        annotations:
          summary: "dogserve {{ $labels.instance }} failed to load model {{ $labels.model }}"
          description: "A load or reload of the model failed (bad file, unsupported op, missing device, warm-up error). A reload failure leaves the previous version serving. DogAdmin.ListLoaded shows the reason."
      # Traffic side: Segment/Orient requests for which no loaded model serves the task (e.g. no
      # CNN configured at all, which DogserveModelNotReady cannot see).
      - alert: DogserveModelUnavailable
        expr: sum by (job, instance) (rate(dog_rejected_requests_total{reason="model_unavailable"}[5m])) > 0
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "dogserve {{ $labels.instance }} has no model for a requested task"
          description: "Segment/Orient requests are refused with UNAVAILABLE because no loaded model serves the task (model not deployed, or failed to load)."
      - alert: DogserveUnknownModelRequested
        expr: sum by (job, instance) (rate(dog_rejected_requests_total{reason="unknown_model"}[5m])) > 0
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "Clients of dogserve {{ $labels.instance }} ask for a model that is not loaded"
          description: "Requests name a model or version this replica does not serve (NOT_FOUND), e.g. clients rolled out before the model."
