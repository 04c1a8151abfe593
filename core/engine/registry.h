// The one place that knows which backends exist (DESIGN §3: an explicit registry, no
// self-registration by static initializers).
#ifndef DOG_CORE_ENGINE_REGISTRY_H_
#define DOG_CORE_ENGINE_REGISTRY_H_

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/backend.h"

namespace dog::engine {

// Names of the backends compiled into this build, in order of preference ("cuda" before "cpu").
std::vector<std::string> CompiledBackends();

// A backend by name. NOT_FOUND for a name this build does not have; UNAVAILABLE when the
// backend is compiled in but its device is missing (e.g. "cuda" without a visible GPU).
absl::StatusOr<std::unique_ptr<Backend>> CreateBackend(std::string_view name);

}  // namespace dog::engine

#endif  // DOG_CORE_ENGINE_REGISTRY_H_
