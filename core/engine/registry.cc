#include "core/engine/registry.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

#if DOG_HAVE_ONEDNN
#include "core/engine/cpu/dnnl_backend.h"
#endif
#if DOG_HAVE_CUDA
#include "core/engine/cuda/cuda_backend.h"
#endif

namespace dog::engine {

std::vector<std::string> CompiledBackends() {
  std::vector<std::string> names;
#if DOG_HAVE_CUDA
  names.push_back("cuda");
#endif
#if DOG_HAVE_ONEDNN
  names.push_back("cpu");
#endif
  return names;
}

absl::StatusOr<std::unique_ptr<Backend>> CreateBackend(std::string_view name) {
#if DOG_HAVE_ONEDNN
  if (name == "cpu") return cpu::CreateDnnlBackend();
#endif
#if DOG_HAVE_CUDA
  if (name == "cuda") return cuda::CreateCudaBackend();
#endif
  return absl::NotFoundError(absl::StrCat(
      "backend '", std::string(name),
      "' is not compiled in; this build has: ", absl::StrJoin(CompiledBackends(), ", ")));
}

}  // namespace dog::engine
