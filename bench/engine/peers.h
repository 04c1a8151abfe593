// Benchmark peers run on the same model in the same process: OpenCV DNN (the ONNX file) and,
// when built with LibTorch, the TorchScript export of the same weights (model.pt beside it) on
// LibTorch's default intra-op thread count and on every hardware thread.
#ifndef DOG_BENCH_ENGINE_PEERS_H_
#define DOG_BENCH_ENGINE_PEERS_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace dog::engine::bench {

class Peer {
 public:
  virtual ~Peer() = default;
  virtual std::string name() const = 0;
  // One forward pass over `batch` inputs of c x h x w float32 (NCHW).
  virtual absl::Status Run(const float* input, int batch) = 0;
};

std::vector<std::shared_ptr<Peer>> MakePeers(const std::string& onnx_path, int c, int h, int w);

// Defined in peer_libtorch.cc. When LibTorch is available: a peer on `threads` intra-op threads,
// named libtorch-fp32-<threads>t, and LibTorch's default intra-op thread count; else null and 0.
std::shared_ptr<Peer> MakeLibTorchPeer(const std::string& script_path, int threads, int c, int h,
                                       int w);
int LibTorchDefaultThreads();

}  // namespace dog::engine::bench

#endif  // DOG_BENCH_ENGINE_PEERS_H_
