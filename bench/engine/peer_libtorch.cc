// The LibTorch peer (CPU, fp32, inference mode): the TorchScript export of the same weights.
#include "bench/engine/peers.h"

#if DOG_BENCH_HAVE_TORCH
#include <torch/script.h>
#endif

namespace dog::engine::bench {

#if DOG_BENCH_HAVE_TORCH
namespace {

class LibTorchPeer final : public Peer {
 public:
  LibTorchPeer(torch::jit::Module module, int c, int h, int w)
      : module_(std::move(module)), c_(c), h_(h), w_(w) {}
  std::string name() const override { return "libtorch-fp32"; }
  absl::Status Run(const float* input, int batch) override {
    try {
      c10::InferenceMode guard;
      auto x = torch::from_blob(const_cast<float*>(input), {batch, c_, h_, w_});
      auto out = module_.forward({x});
      (void)out;
    } catch (const c10::Error& e) {
      return absl::InternalError(e.what());
    }
    return absl::OkStatus();
  }

 private:
  torch::jit::Module module_;
  int c_, h_, w_;
};

}  // namespace

std::shared_ptr<Peer> MakeLibTorchPeer(const std::string& script_path, int c, int h, int w) {
  try {
    auto module = torch::jit::load(script_path);
    module.eval();
    return std::make_shared<LibTorchPeer>(std::move(module), c, h, w);
  } catch (const c10::Error& e) {
    std::fprintf(stderr, "LibTorch cannot load %s: %s\n", script_path.c_str(), e.what());
    return nullptr;
  }
}
#else
std::shared_ptr<Peer> MakeLibTorchPeer(const std::string&, int, int, int) { return nullptr; }
#endif

}  // namespace dog::engine::bench
