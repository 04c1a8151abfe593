# Recording rules for dogserve. Names follow level:metric:operations. Everything here is built
# from the metrics in docs/metrics.md; nothing assumes a metric the server does not export.
#
# Service level objectives (the alert rules and the dashboard use the same numbers):
#   availability: 99.9 % of inference requests answered without a server-side error
#                 (codes INTERNAL, UNAVAILABLE, UNKNOWN, DEADLINE_EXCEEDED, DATA_LOSS);
#   latency:      99 % of successful inference requests (Segment, Orient, Baseline, Stream
#                 frames) take at most 100 ms server-side (stage "total"; the histogram has a
#                 bucket boundary at 0.1 s).
groups:
  - name: dogserve.recording
    interval: 30s
    rules:
      # Throughput and outcomes.
      - record: dog:requests:rate5m
        expr: sum by (job, model, rpc, code) (rate(dog_requests_total[5m]))
      - record: dog:rejected_requests:rate5m
        expr: sum by (job, reason) (rate(dog_rejected_requests_total[5m]))

      # Latency percentiles per model, RPC and stage (aggregated over replicas).
      - record: dog:request_duration_seconds:p50_5m
        expr: histogram_quantile(0.50, sum by (job, model, rpc, stage, le) (rate(dog_request_duration_seconds_bucket[5m])))
      - record: dog:request_duration_seconds:p90_5m
        expr: histogram_quantile(0.90, sum by (job, model, rpc, stage, le) (rate(dog_request_duration_seconds_bucket[5m])))
      - record: dog:request_duration_seconds:p99_5m
        expr: histogram_quantile(0.99, sum by (job, model, rpc, stage, le) (rate(dog_request_duration_seconds_bucket[5m])))

      # Load per replica (the HPA and the saturation alerts look at these).
      - record: dog:queue_depth:max
        expr: max by (job) (dog_queue_depth)
      - record: dog:inflight_requests:sum
        expr: sum by (job) (dog_inflight_requests)

      # CNN models: batching, device work, model queues, frames dropped before compute.
      - record: dog:batch_size:mean5m
        expr: sum by (job, model) (rate(dog_batch_size_sum[5m])) / sum by (job, model) (rate(dog_batch_size_count[5m]))
      - record: dog:device_frames:rate5m
        expr: sum by (job, model) (rate(dog_device_frames_total[5m]))
      - record: dog:model_queue_depth:max
        expr: max by (job, model) (dog_model_queue_depth)
      - record: dog:expired_requests:rate5m
        expr: sum by (job, model, queue) (rate(dog_expired_requests_total[5m]))
      - record: dog:stream_stale_frames_dropped:rate5m
        expr: sum by (job, model) (rate(dog_stream_stale_frames_dropped_total[5m]))
      # Mean share of occupied cells the CNN and the baseline label differently
      # (requests with compare_with_baseline only).
      - record: dog:cnn_baseline_disagreement_ratio:mean5m
        expr: sum by (job, model) (rate(dog_cnn_baseline_disagreement_ratio_sum[5m])) / sum by (job, model) (rate(dog_cnn_baseline_disagreement_ratio_count[5m]))
      # Served model versions per replica (dog_model_loaded is 1 per served version).
      - record: dog:model_loaded:count
        expr: count by (job, instance, model) (dog_model_loaded == 1)

  - name: dogserve.slo
    interval: 30s
    rules:
      # Availability SLI: share of inference requests answered with a server-side error.
      - record: dog:request_server_errors:ratio_rate5m
        expr: |
          sum by (job) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream",code=~"INTERNAL|UNAVAILABLE|UNKNOWN|DEADLINE_EXCEEDED|DATA_LOSS"}[5m]))
            / sum by (job) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream"}[5m]))
      - record: dog:request_server_errors:ratio_rate30m
        expr: |
          sum by (job) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream",code=~"INTERNAL|UNAVAILABLE|UNKNOWN|DEADLINE_EXCEEDED|DATA_LOSS"}[30m]))
            / sum by (job) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream"}[30m]))
      - record: dog:request_server_errors:ratio_rate1h
        expr: |
          sum by (job) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream",code=~"INTERNAL|UNAVAILABLE|UNKNOWN|DEADLINE_EXCEEDED|DATA_LOSS"}[1h]))
            / sum by (job) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream"}[1h]))
      - record: dog:request_server_errors:ratio_rate6h
        expr: |
          sum by (job) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream",code=~"INTERNAL|UNAVAILABLE|UNKNOWN|DEADLINE_EXCEEDED|DATA_LOSS"}[6h]))
            / sum by (job) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream"}[6h]))
      # Client-side errors (bad grids, unknown models): not the server's fault, but worth seeing.
      - record: dog:request_client_errors:ratio_rate5m
        expr: |
          sum by (job) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream",code=~"INVALID_ARGUMENT|NOT_FOUND|FAILED_PRECONDITION|OUT_OF_RANGE"}[5m]))
            / sum by (job) (rate(dog_requests_total{rpc=~"Segment|Orient|Baseline|Stream"}[5m]))

      # Latency SLI: share of successful inference requests slower than 100 ms (stage "total").
      - record: dog:request_latency_slo_violations:ratio_rate5m
        expr: |
          1 - (
            sum by (job) (rate(dog_request_duration_seconds_bucket{stage="total",rpc=~"Segment|Orient|Baseline|Stream",le="0.1"}[5m]))
              / sum by (job) (rate(dog_request_duration_seconds_count{stage="total",rpc=~"Segment|Orient|Baseline|Stream"}[5m]))
          )
      - record: dog:request_latency_slo_violations:ratio_rate30m
        expr: |
          1 - (
            sum by (job) (rate(dog_request_duration_seconds_bucket{stage="total",rpc=~"Segment|Orient|Baseline|Stream",le="0.1"}[30m]))
              / sum by (job) (rate(dog_request_duration_seconds_count{stage="total",rpc=~"Segment|Orient|Baseline|Stream"}[30m]))
          )
      - record: dog:request_latency_slo_violations:ratio_rate1h
        expr: |
          1 - (
            sum by (job) (rate(dog_request_duration_seconds_bucket{stage="total",rpc=~"Segment|Orient|Baseline|Stream",le="0.1"}[1h]))
              / sum by (job) (rate(dog_request_duration_seconds_count{stage="total",rpc=~"Segment|Orient|Baseline|Stream"}[1h]))
          )
      - record: dog:request_latency_slo_violations:ratio_rate6h
        expr: |
          1 - (
            sum by (job) (rate(dog_request_duration_seconds_bucket{stage="total",rpc=~"Segment|Orient|Baseline|Stream",le="0.1"}[6h]))
              / sum by (job) (rate(dog_request_duration_seconds_count{stage="total",rpc=~"Segment|Orient|Baseline|Stream"}[6h]))
          )
