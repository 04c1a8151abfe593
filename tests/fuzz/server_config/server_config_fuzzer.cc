// Fuzz target: bytes -> dog::server::ApplyYamlConfig -> CheckConfig -> EffectiveSettings of every
// model entry. The parser reads operator-supplied files (and re-reads them on SIGHUP), so a bad
// file must always be an error with a message, never a crash or an exception.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "server/config.h"
#include "server/model_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  dog::server::ServerConfig config;
  const absl::Status applied = dog::server::ApplyYamlConfig(text, &config);
  if (!applied.ok()) {
    if (applied.message().empty()) std::abort();  // every error names what is wrong
    return 0;
  }
  const absl::Status checked = dog::server::CheckConfig(config);
  if (!checked.ok() && checked.message().empty()) std::abort();
  if (checked.ok()) {
    for (const dog::server::ModelSpec& spec : config.models) {
      const dog::server::ModelSettings s =
          dog::server::EffectiveSettings(config.model_defaults, spec);
      if (!dog::server::CheckModelSettings(s, "").ok()) std::abort();  // checked above
      if (!dog::server::IsSafeModelName(spec.name)) std::abort();
    }
  }
  return 0;
}
