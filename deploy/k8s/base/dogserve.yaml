# Default dogserve configuration (used by `make run`). Keys are the command-line flag names
# without the leading dashes; flags given on the command line override these values.
listen: 0.0.0.0:50051            # gRPC (dog.v1.DogInference, grpc.health.v1, reflection)
metrics-listen: 0.0.0.0:9464     # Prometheus text format at /metrics; "" disables it
workers: 2                       # threads computing frames
queue-size: 64                   # frames waiting for a worker; beyond: UNAVAILABLE (retry hint)
max-receive-mib: 64              # largest request; beyond: RESOURCE_EXHAUSTED
drain-timeout-s: 10              # SIGTERM/SIGINT: longest wait for in-flight work
stream-window: 8                 # frames of one Stream in flight at once

# Model "nuss_baseline" (Nuss et al., thesis §4.1.2): defaults for requests that leave them unset.
baseline:
  occupancy-threshold: 0.7       # pignistic BetP(O) >= this: occupied
  mahalanobis-threshold: 3.0     # Mahalanobis distance of the mean velocity >= this: dynamic
clustering:
  eps-cells: 2.0                 # DBSCAN neighbourhood radius, cells
  min-pts: 3                     # DBSCAN minPts (the cell itself included)
