#include "server/config.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"
#include "absl/strings/strip.h"
#include "yaml-cpp/yaml.h"

namespace dog::server {
namespace {

// One configurable key: its name (YAML path joined with '.', also accepted as --name) and how
// a textual value is stored.
struct Key {
  const char* name;
  const char* help;
  std::function<absl::Status(absl::string_view value, ServerConfig* config)> set;
};

absl::Status BadValue(absl::string_view key, absl::string_view value, absl::string_view expected) {
  return absl::InvalidArgumentError(
      absl::StrCat(key, ": expected ", expected, ", got \"", value, "\""));
}

template <typename Field>
std::function<absl::Status(absl::string_view, ServerConfig*)> IntKey(const char* name,
                                                                     Field field) {
  return [name, field](absl::string_view value, ServerConfig* config) -> absl::Status {
    int v = 0;
    if (!absl::SimpleAtoi(value, &v)) return BadValue(name, value, "an integer");
    field(config) = v;
    return absl::OkStatus();
  };
}

template <typename Field>
std::function<absl::Status(absl::string_view, ServerConfig*)> FloatKey(const char* name,
                                                                       Field field) {
  return [name, field](absl::string_view value, ServerConfig* config) -> absl::Status {
    double v = 0;
    if (!absl::SimpleAtod(value, &v) || !std::isfinite(v)) {
      return BadValue(name, value, "a finite number");
    }
    field(config) = static_cast<std::remove_reference_t<decltype(field(config))>>(v);
    return absl::OkStatus();
  };
}

template <typename Field>
std::function<absl::Status(absl::string_view, ServerConfig*)> BoolKey(const char* name,
                                                                      Field field) {
  return [name, field](absl::string_view value, ServerConfig* config) -> absl::Status {
    if (value == "true" || value == "yes" || value == "1") {
      field(config) = true;
    } else if (value == "false" || value == "no" || value == "0") {
      field(config) = false;
    } else {
      return BadValue(name, value, "true or false");
    }
    return absl::OkStatus();
  };
}

std::function<absl::Status(absl::string_view, ServerConfig*)> ModelDefaultKey(const char* name) {
  return [name](absl::string_view value, ServerConfig* config) -> absl::Status {
    absl::string_view key = name;
    absl::ConsumePrefix(&key, "model-defaults.");
    return SetModelSetting(key, value, name, &config->model_defaults);
  };
}

template <typename Field>
std::function<absl::Status(absl::string_view, ServerConfig*)> StringKey(Field field) {
  return [field](absl::string_view value, ServerConfig* config) -> absl::Status {
    field(config) = std::string(value);
    return absl::OkStatus();
  };
}

const std::vector<Key>& Keys() {
  // Built once; immutable afterwards.
  static const std::vector<Key> keys = {
      {"listen",
       "gRPC listen address host:port (port 0: any free port), or unix:PATH for a Unix domain "
       "socket (clients on the same host)",
       StringKey([](ServerConfig* c) -> std::string& { return c->listen; })},
      {"metrics-listen", "Prometheus endpoint host:port, served at /metrics (\"\": off)",
       StringKey([](ServerConfig* c) -> std::string& { return c->metrics_listen; })},
      {"workers", "worker threads (1..256)",
       IntKey("workers", [](ServerConfig* c) -> int& { return c->workers; })},
      {"queue-size", "frames waiting for a worker before UNAVAILABLE (1..100000)",
       IntKey("queue-size", [](ServerConfig* c) -> int& { return c->queue_size; })},
      {"max-queue-wait-ms",
       "longest queue wait before UNAVAILABLE, worker and model queues (0..60000 ms; 0: off)",
       IntKey("max-queue-wait-ms", [](ServerConfig* c) -> int& { return c->max_queue_wait_ms; })},
      {"max-receive-mib", "largest request message in MiB (1..2047)",
       IntKey("max-receive-mib", [](ServerConfig* c) -> int& { return c->max_receive_mib; })},
      {"shutdown-grace-s",
       "on SIGTERM/SIGINT, keep serving this long while NOT_SERVING so that health-checking "
       "clients move away (0..600 s)",
       FloatKey("shutdown-grace-s",
                [](ServerConfig* c) -> double& { return c->shutdown_grace_s; })},
      {"drain-timeout-s", "on SIGTERM/SIGINT, longest wait for in-flight work (0..3600 s)",
       FloatKey("drain-timeout-s", [](ServerConfig* c) -> double& { return c->drain_timeout_s; })},
      {"stream-window", "frames of one stream in flight at once (1..1024)",
       IntKey("stream-window", [](ServerConfig* c) -> int& { return c->stream_window; })},
      {"baseline.occupancy-threshold", "default BetP(O) occupancy threshold ([0, 1])",
       FloatKey("baseline.occupancy-threshold",
                [](ServerConfig* c) -> float& { return c->baseline.occupancy_threshold; })},
      {"baseline.mahalanobis-threshold", "default Mahalanobis distance threshold (>= 0)",
       FloatKey("baseline.mahalanobis-threshold",
                [](ServerConfig* c) -> float& { return c->baseline.mahalanobis_threshold; })},
      {"clustering.eps-cells", "default DBSCAN radius in cells (> 0)",
       FloatKey("clustering.eps-cells",
                [](ServerConfig* c) -> float& { return c->clustering.eps_cells; })},
      {"clustering.min-pts", "default DBSCAN minPts (>= 1)",
       IntKey("clustering.min-pts", [](ServerConfig* c) -> int& { return c->clustering.min_pts; })},
      {"models-dir", "model repositories <dir>/<name>/<version>/model.onnx, ':'-separated",
       StringKey([](ServerConfig* c) -> std::string& { return c->models_dir; })},
      {"backend", "default backend of the models: auto (cuda with a GPU, else cpu), cpu, cuda",
       StringKey([](ServerConfig* c) -> std::string& { return c->backend; })},
      {"default-model", "model for Segment/Orient requests naming none (\"\": first CNN)",
       StringKey([](ServerConfig* c) -> std::string& { return c->default_model; })},
      {"model-scan", "also serve every model found in models-dir, newest version (true/false)",
       BoolKey("model-scan", [](ServerConfig* c) -> bool& { return c->model_scan; })},
      {"model-defaults.backend", "backend of models that set none (\"\": `backend`)",
       ModelDefaultKey("model-defaults.backend")},
      {"model-defaults.precision", "fp32, tf32, bf16, fp16 (\"\": the backend's default)",
       ModelDefaultKey("model-defaults.precision")},
      {"model-defaults.sessions", "engine sessions per model, run concurrently (1..64)",
       ModelDefaultKey("model-defaults.sessions")},
      {"model-defaults.max-batch", "largest batch of frames per engine call (1..256)",
       ModelDefaultKey("model-defaults.max-batch")},
      {"model-defaults.max-queue-delay-us", "longest wait for a batch to fill (0..1000000 us)",
       ModelDefaultKey("model-defaults.max-queue-delay-us")},
      {"model-defaults.wait-when-idle",
       "a frame of an idle model also waits max-queue-delay-us for a batch (true/false)",
       ModelDefaultKey("model-defaults.wait-when-idle")},
      {"model-defaults.queue-size", "frames waiting per model before UNAVAILABLE (1..100000)",
       ModelDefaultKey("model-defaults.queue-size")},
      {"model-defaults.devices",
       "devices of the backend each model runs on, `sessions` per device: all, or 0,1,...",
       ModelDefaultKey("model-defaults.devices")},
      {"tls-cert", "server certificate chain, PEM (with tls-key: TLS)",
       StringKey([](ServerConfig* c) -> std::string& { return c->tls_cert; })},
      {"tls-key", "server private key, PEM",
       StringKey([](ServerConfig* c) -> std::string& { return c->tls_key; })},
      {"tls-client-ca", "CA bundle, PEM: require and verify client certificates (mTLS)",
       StringKey([](ServerConfig* c) -> std::string& { return c->tls_client_ca; })},
      {"inference-token-file", "bearer tokens for DogInference, one per line (\"\": no check)",
       StringKey([](ServerConfig* c) -> std::string& { return c->inference_token_file; })},
      {"admin-token-file", "bearer tokens for DogAdmin, one per line",
       StringKey([](ServerConfig* c) -> std::string& { return c->admin_token_file; })},
      {"reflection", "serve gRPC server reflection (true/false)",
       BoolKey("reflection", [](ServerConfig* c) -> bool& { return c->reflection; })},
      {"shared-memory",
       "accept RegisterSharedMemory from Unix-socket and loopback clients (true/false)",
       BoolKey("shared-memory", [](ServerConfig* c) -> bool& { return c->shared_memory; })},
  };
  return keys;
}

const Key* FindKey(absl::string_view name) {
  for (const Key& key : Keys()) {
    if (name == key.name) return &key;
  }
  return nullptr;
}

std::string KnownKeys() {
  return absl::StrJoin(Keys(), ", ", [](std::string* out, const Key& k) { out->append(k.name); });
}

// A YAML list of device ordinals as the `devices` text ParseDevicePlacement reads ("0,1").
absl::StatusOr<std::string> JoinDeviceList(const YAML::Node& list, absl::string_view key) {
  std::vector<std::string> ordinals;
  for (const YAML::Node& v : list) {
    if (!v.IsScalar()) {
      return absl::InvalidArgumentError(absl::StrCat(key, ": expected device ordinals"));
    }
    ordinals.push_back(v.Scalar());
  }
  return absl::StrJoin(ordinals, ",");
}

// `models:` — a list of mappings whose values are scalars (or, for `versions`, a scalar or a
// list of scalars); replaces any earlier list.
absl::Status ApplyModels(const YAML::Node& node, ServerConfig* config) {
  config->models.clear();
  if (node.IsNull()) return absl::OkStatus();
  if (!node.IsSequence()) {
    return absl::InvalidArgumentError("models: expected a list of {name: ..., ...} entries");
  }
  int index = 0;
  for (const YAML::Node& item : node) {
    const std::string prefix = absl::StrCat("models[", index, "]");
    if (!item.IsMap()) {
      return absl::InvalidArgumentError(absl::StrCat(prefix, ": expected a mapping"));
    }
    std::vector<std::pair<std::string, std::string>> entries;
    for (const auto& kv : item) {
      const std::string key = kv.first.as<std::string>();
      if (kv.second.IsSequence() && (key == "versions" || key == "version")) {
        for (const YAML::Node& v : kv.second) {
          if (!v.IsScalar()) {
            return absl::InvalidArgumentError(
                absl::StrCat(prefix, ".", key, ": expected version names"));
          }
          entries.emplace_back(key, v.Scalar());
        }
        continue;
      }
      if (kv.second.IsSequence() && key == "devices") {
        absl::StatusOr<std::string> ordinals =
            JoinDeviceList(kv.second, absl::StrCat(prefix, ".", key));
        if (!ordinals.ok()) return ordinals.status();
        entries.emplace_back(key, *std::move(ordinals));
        continue;
      }
      if (!kv.second.IsScalar() && !kv.second.IsNull()) {
        return absl::InvalidArgumentError(
            absl::StrCat(prefix, ".", key, ": expected a single value"));
      }
      entries.emplace_back(key, kv.second.IsNull() ? "" : kv.second.Scalar());
    }
    absl::StatusOr<ModelSpec> spec = ParseModelSpec(index, entries);
    if (!spec.ok()) return spec.status();
    config->models.push_back(*std::move(spec));
    ++index;
  }
  return absl::OkStatus();
}

absl::Status ApplyNode(const YAML::Node& node, const std::string& prefix, ServerConfig* config) {
  if (!node.IsMap()) {
    return absl::InvalidArgumentError(
        absl::StrCat(prefix.empty() ? "config" : prefix, ": expected a mapping of keys to values"));
  }
  for (const auto& entry : node) {
    const std::string name = prefix + entry.first.as<std::string>();
    if (name == "models") {
      if (absl::Status s = ApplyModels(entry.second, config); !s.ok()) return s;
      continue;
    }
    if (entry.second.IsMap()) {
      if (absl::Status s = ApplyNode(entry.second, name + ".", config); !s.ok()) return s;
      continue;
    }
    const Key* key = FindKey(name);
    if (key == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("unknown config key \"", name, "\"; known keys: ", KnownKeys()));
    }
    std::string value;
    if (entry.second.IsSequence() && name == "model-defaults.devices") {
      absl::StatusOr<std::string> ordinals = JoinDeviceList(entry.second, name);
      if (!ordinals.ok()) return ordinals.status();
      value = *std::move(ordinals);
    } else if (!entry.second.IsScalar() && !entry.second.IsNull()) {
      return absl::InvalidArgumentError(absl::StrCat(name, ": expected a single value"));
    } else {
      value = entry.second.IsNull() ? "" : entry.second.Scalar();
    }
    if (absl::Status s = key->set(value, config); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status CheckRange(absl::string_view key, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    return absl::InvalidArgumentError(
        absl::StrCat(key, ": expected ", lo, "..", hi, ", got ", value));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status CheckConfig(const ServerConfig& c) {
  if (c.listen.empty()) {
    return absl::InvalidArgumentError("listen: expected host:port or unix:PATH, got \"\"");
  }
  absl::Status s = CheckRange("workers", c.workers, 1, 256);
  if (s.ok()) s = CheckRange("queue-size", c.queue_size, 1, 100000);
  if (s.ok()) s = CheckRange("max-queue-wait-ms", c.max_queue_wait_ms, 0, 60000);
  if (s.ok()) s = CheckRange("max-receive-mib", c.max_receive_mib, 1, 2047);
  if (s.ok()) s = CheckRange("shutdown-grace-s", c.shutdown_grace_s, 0, 600);
  if (s.ok()) s = CheckRange("drain-timeout-s", c.drain_timeout_s, 0, 3600);
  if (s.ok()) s = CheckRange("stream-window", c.stream_window, 1, 1024);
  if (s.ok()) s = CheckBaselineParams(c.baseline);
  if (s.ok()) s = CheckClusterParams(c.clustering);
  if (s.ok() && c.backend != "auto" && c.backend != "cpu" && c.backend != "cuda") {
    s = absl::InvalidArgumentError(
        absl::StrCat("backend: expected auto, cpu or cuda, got \"", c.backend, "\""));
  }
  if (s.ok()) s = CheckModelSettings(c.model_defaults, "model-defaults.");
  if (s.ok()) s = CheckModelSpecs(c.models);
  if (s.ok() && !c.default_model.empty() && !IsSafeModelName(c.default_model)) {
    s = absl::InvalidArgumentError(
        absl::StrCat("default-model: expected a model name, got \"", c.default_model, "\""));
  }
  if (s.ok() && c.tls_cert.empty() != c.tls_key.empty()) {
    s = absl::InvalidArgumentError("tls-cert, tls-key: expected both (TLS) or neither");
  }
  if (s.ok() && !c.tls_client_ca.empty() && c.tls_cert.empty()) {
    s = absl::InvalidArgumentError("tls-client-ca: needs tls-cert and tls-key (mTLS is TLS)");
  }
  return s;
}

absl::Status ApplyYamlConfig(absl::string_view yaml_text, ServerConfig* config) {
  try {
    const YAML::Node root = YAML::Load(std::string(yaml_text));
    if (root.IsNull()) return absl::OkStatus();  // empty file: all defaults
    return ApplyNode(root, "", config);
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("config: invalid YAML: ", e.what()));
  }
}

absl::StatusOr<CommandLine> ParseCommandLine(const std::vector<std::string>& args) {
  CommandLine out;
  std::vector<std::pair<const Key*, std::string>> flags;
  std::string config_path;
  for (std::size_t i = 1; i < args.size(); ++i) {
    absl::string_view arg = args[i];
    if (arg == "--help" || arg == "-h") {
      out.help = true;
      return out;
    }
    if (!absl::ConsumePrefix(&arg, "--")) {
      return absl::InvalidArgumentError(
          absl::StrCat("unexpected argument \"", arg, "\" (see --help)"));
    }
    std::string name(arg);
    std::string value;
    bool has_value = false;
    if (const std::size_t eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name.resize(eq);
      has_value = true;
    }
    const Key* key = name == "config" ? nullptr : FindKey(name);
    if (name != "config" && key == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("unknown flag --", name, " (see --help)"));
    }
    if (!has_value) {
      if (i + 1 >= args.size()) {
        return absl::InvalidArgumentError(absl::StrCat("--", name, ": missing value"));
      }
      value = args[++i];
    }
    if (key == nullptr) {
      config_path = value;
    } else {
      flags.emplace_back(key, value);
    }
  }
  ServerConfig base;
  base.config_path = config_path;
  for (const auto& [key, value] : flags) base.flag_overrides.emplace_back(key->name, value);
  absl::StatusOr<ServerConfig> config = RereadConfig(base);
  if (!config.ok()) return config.status();
  out.config = *std::move(config);
  return out;
}

absl::StatusOr<ServerConfig> RereadConfig(const ServerConfig& previous) {
  ServerConfig config;
  config.config_path = previous.config_path;
  config.flag_overrides = previous.flag_overrides;
  if (!config.config_path.empty()) {
    std::ifstream in(config.config_path);
    if (!in) {
      return absl::NotFoundError(
          absl::StrCat("--config: cannot read \"", config.config_path, "\""));
    }
    std::stringstream text;
    text << in.rdbuf();
    if (absl::Status s = ApplyYamlConfig(text.str(), &config); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(config.config_path, ": ", s.message()));
    }
  }
  for (const auto& [name, value] : config.flag_overrides) {
    const Key* key = FindKey(name);
    if (key == nullptr) return absl::InvalidArgumentError(absl::StrCat("unknown flag --", name));
    if (absl::Status s = key->set(value, &config); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("--", s.message()));
    }
  }
  if (absl::Status s = CheckConfig(config); !s.ok()) return s;
  return config;
}

std::string UsageText() {
  std::string text =
      "Usage: dogserve [--config FILE] [--KEY VALUE | --KEY=VALUE]...\n"
      "Serves dog.v1.DogInference over gRPC and Prometheus metrics over HTTP.\n"
      "Flags override the YAML file; YAML keys are the flag names (nested for baseline.*,\n"
      "clustering.* and model-defaults.*). The models: list is file only (docs/serving.md).\n"
      "SIGHUP re-reads the file and loads, reloads or unloads models to match it.\n\n"
      "  --config FILE                        YAML configuration file\n";
  const ServerConfig defaults;
  for (const Key& key : Keys()) {
    absl::StrAppend(&text, "  --", key.name,
                    std::string(key.name).size() < 35
                        ? std::string(35 - std::string(key.name).size(), ' ')
                        : " ",
                    key.help, "\n");
  }
  absl::StrAppend(&text, "  --help                               this text\n",
                  "\nExit status: 0 after a clean shutdown (SIGTERM/SIGINT), 1 when serving "
                  "fails, 2 for a bad command line or configuration.\n");
  return text;
}

}  // namespace dog::server
