#include "server/registry_setup.h"

#include <utility>

#include "server/baseline_servable.h"

namespace dog::server {

absl::StatusOr<std::unique_ptr<ModelRegistry>> BuildModelRegistry(const ServerConfig& config) {
  auto registry = std::make_unique<ModelRegistry>();
  absl::StatusOr<std::unique_ptr<BaselineServable>> baseline =
      BaselineServable::Create(config.baseline, config.clustering);
  if (!baseline.ok()) return baseline.status();
  if (absl::Status s = registry->Register(std::move(*baseline)); !s.ok()) return s;
  return registry;
}

}  // namespace dog::server
