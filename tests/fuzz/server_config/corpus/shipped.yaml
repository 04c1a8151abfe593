# Default dogserve configuration (used by `make run`). Keys are the command-line flag names
# without the leading dashes; flags given on the command line override these values.
listen: 0.0.0.0:50051            # gRPC (dog.v1.DogInference, grpc.health.v1, reflection)
metrics-listen: 0.0.0.0:9464     # Prometheus text format at /metrics; "" disables it
workers: 2                       # threads computing frames
queue-size: 64                   # frames waiting for a worker; beyond: UNAVAILABLE (retry hint)
max-receive-mib: 64              # largest request; beyond: RESOURCE_EXHAUSTED
shutdown-grace-s: 1              # SIGTERM/SIGINT: NOT_SERVING, new calls still served this long
drain-timeout-s: 10              # SIGTERM/SIGINT: then the longest wait for in-flight work
stream-window: 8                 # frames of one Stream in flight at once

# Model "nuss_baseline" (Nuss et al., thesis §4.1.2): defaults for requests that leave them unset.
baseline:
  occupancy-threshold: 0.7       # pignistic BetP(O) >= this: occupied
  mahalanobis-threshold: 3.0     # Mahalanobis distance of the mean velocity >= this: dynamic
clustering:
  eps-cells: 2.0                 # DBSCAN neighbourhood radius, cells
  min-pts: 3                     # DBSCAN minPts (the cell itself included)

# Models (docs/serving.md): <models-dir>/<name>/<version>/model.onnx, warmed up before SERVING.
# With model-scan every model folder found is served (newest version) with model-defaults; a
# `models:` entry names a model explicitly and overrides the defaults. A models-dir without any
# model serves the baseline only (one log line says so).
models-dir: models               # ':'-separated list of repositories, first match wins
backend: auto                    # auto (cuda when a GPU is visible, else cpu) | cpu | cuda
default-model: ""                # Segment/Orient without model_name: "" = first CNN loaded
model-scan: true
model-defaults:
  precision: ""                  # "" = the backend's default (cpu fp32, cuda per device)
  sessions: 1                    # engine sessions per model, each with its own thread
  max-batch: 4                   # frames per engine call
  max-queue-delay-us: 1000       # longest wait for a batch to fill (while the model is busy)
  wait-when-idle: false          # true: a lone frame of an idle model waits the delay too
  queue-size: 64                 # frames waiting per model; beyond: UNAVAILABLE (retry hint)
models:
  - name: vgg_fcn8s              # the shipped VGG model (first CNN: the default), when present
    optional: true               # missing: a log line, not an error
  - name: vgg_fcn32s             # the VGG FCN-32s it was trained from, when present
    optional: true
  - name: alex_fcn32s            # the shipped AlexNet model, when present
    optional: true

# Security (docs/serving.md): all off by default; paths to files mounted at run time.
tls-cert: ""                     # PEM certificate chain (with tls-key: TLS)
tls-key: ""
tls-client-ca: ""                # PEM CA bundle: clients must present a certificate (mTLS)
inference-token-file: ""         # bearer tokens for DogInference, one per line
admin-token-file: ""             # bearer tokens for DogAdmin (and DogInference)
reflection: true
shared-memory: false             # true: clients on this host may pass planes in memfds
