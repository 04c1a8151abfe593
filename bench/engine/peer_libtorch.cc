// The LibTorch peer (CPU, fp32, inference mode): the TorchScript export of the same weights, run
// on a given number of intra-op threads. engine_bench measures two: LibTorch as Debian ships it
// (one intra-op thread unless OMP_NUM_THREADS says otherwise) and on every hardware thread.
//
// LibTorch's OpenMP backend sets the calling thread's OpenMP thread count to its own intra-op
// count. oneDNN (our cpu backend) takes its thread count from the calling thread's OpenMP
// setting, so each call restores it: without that every row measured after a one-thread
// LibTorch row on the benchmark's thread ran on one core.
#include "bench/engine/peers.h"

#if DOG_BENCH_HAVE_TORCH
#include <ATen/Parallel.h>
#include <omp.h>
#include <torch/script.h>
#endif

#include "absl/strings/str_cat.h"

namespace dog::engine::bench {

#if DOG_BENCH_HAVE_TORCH
namespace {

// Restores the calling thread's OpenMP thread count on scope exit.
class OmpThreadsGuard {
 public:
  OmpThreadsGuard() : threads_(omp_get_max_threads()) {}
  ~OmpThreadsGuard() { omp_set_num_threads(threads_); }
  OmpThreadsGuard(const OmpThreadsGuard&) = delete;
  OmpThreadsGuard& operator=(const OmpThreadsGuard&) = delete;

 private:
  int threads_;
};

class LibTorchPeer final : public Peer {
 public:
  LibTorchPeer(torch::jit::Module module, int threads, int c, int h, int w)
      : module_(std::move(module)), threads_(threads), c_(c), h_(h), w_(w) {}
  std::string name() const override { return absl::StrCat("libtorch-fp32-", threads_, "t"); }
  absl::Status Run(const float* input, int batch) override {
    OmpThreadsGuard restore;
    try {
      // LibTorch's OpenMP backend runs on the calling thread's OpenMP team; at::set_num_threads
      // would also clear its oneDNN primitive cache on every call.
      omp_set_num_threads(threads_);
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
  int threads_, c_, h_, w_;
};

}  // namespace

std::shared_ptr<Peer> MakeLibTorchPeer(const std::string& script_path, int threads, int c, int h,
                                       int w) {
  OmpThreadsGuard restore;
  try {
    auto module = torch::jit::load(script_path);
    module.eval();
    return std::make_shared<LibTorchPeer>(std::move(module), threads, c, h, w);
  } catch (const c10::Error& e) {
    std::fprintf(stderr, "LibTorch cannot load %s: %s\n", script_path.c_str(), e.what());
    return nullptr;
  }
}

int LibTorchDefaultThreads() {
  OmpThreadsGuard restore;
  return at::get_num_threads();
}
#else
std::shared_ptr<Peer> MakeLibTorchPeer(const std::string&, int, int, int, int) { return nullptr; }
int LibTorchDefaultThreads() { return 0; }
#endif

}  // namespace dog::engine::bench
