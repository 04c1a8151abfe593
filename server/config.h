// dogserve configuration: one plain struct, filled from an optional YAML file and command-line
// flags (flags override the file). No global flag objects. Keys in the YAML file are the flag
// names without the leading dashes (configs/dogserve.yaml):
//
//   listen: 0.0.0.0:50051           --listen
//   metrics-listen: 0.0.0.0:9464    --metrics-listen ("" disables the endpoint)
//   workers: 2                      --workers
//   queue-size: 64                  --queue-size
//   max-queue-wait-ms: 0            --max-queue-wait-ms (0: queues bounded in count only)
//   max-receive-mib: 64             --max-receive-mib
//   shutdown-grace-s: 0             --shutdown-grace-s
//   drain-timeout-s: 10             --drain-timeout-s
//   stream-window: 8                --stream-window
//   baseline:                       (file only)
//     occupancy-threshold: 0.7
//     mahalanobis-threshold: 3.0
//   clustering:                     (file only)
//     eps-cells: 2.0
//     min-pts: 3
//   models-dir: models              --models-dir (repositories, ':'-separated)
//   backend: auto                   --backend (auto | cpu | cuda), default of every model
//   default-model: ""               --default-model (Segment/Orient without model_name)
//   model-scan: false               --model-scan (also serve every model found in models-dir)
//   model-defaults:                 --model-defaults.KEY (backend, precision, sessions,
//     max-batch: 4                    max-batch, max-queue-delay-us, queue-size)
//   models:                         (file only) list of {name, versions, optional, KEY...}
//     - name: vgg_fcn8s
//       versions: latest            latest | all | [1, 2]
//       optional: true              missing folder: a log line, not an error
//   tls-cert, tls-key: PEM files    --tls-cert / --tls-key (both or neither: TLS)
//   tls-client-ca: PEM file         --tls-client-ca (mTLS: clients must present a cert it signed)
//   inference-token-file: FILE      --inference-token-file (bearer tokens, one per line)
//   admin-token-file: FILE          --admin-token-file (tokens for dog.v1.DogAdmin)
//   reflection: true                --reflection (server reflection on/off)
//   shared-memory: false            --shared-memory (RegisterSharedMemory from local peers)
#ifndef DOG_SERVER_CONFIG_H_
#define DOG_SERVER_CONFIG_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/baseline/nuss_baseline.h"
#include "core/objects/objects.h"
#include "server/model_config.h"

namespace dog::server {

struct ServerConfig {
  // gRPC listen address host:port; port 0 picks a free port.
  std::string listen = "0.0.0.0:50051";
  // Prometheus endpoint host:port (served at /metrics); empty: no endpoint.
  std::string metrics_listen = "0.0.0.0:9464";
  int workers = 2;      // worker threads, 1..256
  int queue_size = 64;  // frames waiting for a worker, 1..100000
  // Longest wait in the worker queue and in each model queue (beyond max-queue-delay-us) before
  // a frame is answered UNAVAILABLE, 0..60000 ms; 0: the queues are bounded in count only.
  int max_queue_wait_ms = 0;
  int max_receive_mib = 64;  // largest accepted request message, 1..2047 MiB
  // SIGTERM: how long the server keeps serving after health goes NOT_SERVING, so that
  // health-checking clients and load balancers move away before new calls are refused (gRPC
  // cancels calls that arrive once it shuts down), 0..600 s.
  double shutdown_grace_s = 0;
  double drain_timeout_s = 10;  // SIGTERM: longest wait for in-flight work, 0..3600 s
  int stream_window = 8;        // frames of one stream in flight at once, 1..1024
  BaselineParams baseline;      // defaults for requests that leave thresholds unset
  ClusterParams clustering;

  // Models (docs/serving.md). Repositories searched for <name>/<version>/model.onnx.
  std::string models_dir = "models";
  std::string backend = "auto";  // default backend of every model: auto, cpu, cuda
  std::string default_model;     // "" = the first CNN model loaded
  bool model_scan = false;       // serve every model folder found, with model_defaults
  ModelSettings model_defaults;
  std::vector<ModelSpec> models;

  // Security (docs/serving.md, "Security"). Paths of PEM files / token files; empty = off.
  std::string tls_cert;
  std::string tls_key;
  std::string tls_client_ca;
  std::string inference_token_file;
  std::string admin_token_file;
  bool reflection = true;
  // Accept RegisterSharedMemory from Unix-socket and loopback peers (docs/shared-memory.md).
  bool shared_memory = false;

  // The --config file this config was read from ("" when none); SIGHUP and ReloadConfig re-read
  // it. Not a key.
  std::string config_path;
  // The command-line flags applied after the file, re-applied on every re-read. Not a key.
  std::vector<std::pair<std::string, std::string>> flag_overrides;
};

// INVALID_ARGUMENT naming the key when a value is out of range.
absl::Status CheckConfig(const ServerConfig& config);

// Applies a YAML document to `config` (only keys present change). INVALID_ARGUMENT naming the key
// for unknown keys, wrong types or out-of-range values, and for YAML syntax errors.
absl::Status ApplyYamlConfig(absl::string_view yaml_text, ServerConfig* config);

struct CommandLine {
  bool help = false;
  ServerConfig config;
};

// Parses argv (argv[0] skipped): --flag VALUE or --flag=VALUE, --config FILE, --help/-h.
// Loads the --config file first, then applies the other flags, then CheckConfig().
// INVALID_ARGUMENT for unknown flags, missing or bad values; NOT_FOUND for an unreadable file.
absl::StatusOr<CommandLine> ParseCommandLine(const std::vector<std::string>& args);

// Usage text for --help.
std::string UsageText();

// Re-reads `previous.config_path` (when set) from scratch and applies `previous.flag_overrides`
// again, as at start-up (SIGHUP, DogAdmin.ReloadConfig). INVALID_ARGUMENT / NOT_FOUND like
// ParseCommandLine.
absl::StatusOr<ServerConfig> RereadConfig(const ServerConfig& previous);

}  // namespace dog::server

#endif  // DOG_SERVER_CONFIG_H_
