// A Graph compiled into oneDNN primitives for one batch size and precision: layouts chosen by
// the library (format_tag::any), Conv/ConvTranspose with fused bias and activation (post-ops),
// reorders inserted wherever a consumer wants another layout, weights reordered once.
// Immutable after Build and shared by every session (oneDNN primitives are thread-safe; the
// sessions own the activations and the scratchpad, see DnnlSession).
//
// Internal to the cpu backend. Build throws nothing: dnnl::error becomes absl::Status.
#ifndef DOG_CORE_ENGINE_CPU_DNNL_PLAN_H_
#define DOG_CORE_ENGINE_CPU_DNNL_PLAN_H_

#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/backend.h"
#include "core/engine/graph.h"
#include "oneapi/dnnl/dnnl.hpp"

namespace dog::engine::cpu {

// Buffer indices below 0 name the caller's memory: the user input and the user outputs.
inline constexpr int kUserInput = -1;
inline int UserOutput(int k) { return -2 - k; }

struct BufferRef {
  int buffer = 0;
  bool view = false;           // use view_md over the buffer's storage (a crop)
  dnnl::memory::desc view_md;  // submemory descriptor when view
};

// Host code run in place of a primitive, over the step's bound arguments (DNNL_ARG_* -> memory).
using HostKernel = std::function<void(const std::unordered_map<int, dnnl::memory>& args)>;

struct Step {
  std::string name;                             // graph node name (or "reorder ...")
  dnnl::primitive primitive;                    // empty when `host` is set
  HostKernel host;                              // our own code for a case oneDNN runs slowly
  std::vector<std::pair<int, BufferRef>> args;  // DNNL_ARG_* -> activation buffer
  std::vector<std::pair<int, dnnl::memory>> constants;  // DNNL_ARG_* -> weights / bias
  bool uses_scratchpad = false;
  std::string impl;  // oneDNN's implementation, e.g. "jit:avx512_core" (profiling)
};

// "convolution", "deconvolution", "pooling", "reorder", ..., "host" (profiling).
const char* StepKindName(const Step& step);

// Runs one step on `stream` (a primitive) or on the calling thread (a host kernel; the stream is
// waited for first). Throws dnnl::error like dnnl::primitive::execute.
void ExecuteStep(const Step& step, dnnl::stream& stream,
                 const std::unordered_map<int, dnnl::memory>& args);

// Reordered weights, keyed by node index and layout, shared by the plans of all batch sizes.
class WeightCache {
 public:
  // Returns `user` reordered into `md` (cached).
  dnnl::memory Get(int node, const dnnl::memory& user, const dnnl::memory::desc& md,
                   const dnnl::engine& engine, dnnl::stream& stream);

 private:
  std::map<int, std::vector<std::pair<dnnl::memory::desc, dnnl::memory>>> cache_;
};

class DnnlPlan {
 public:
  DnnlPlan() = default;  // empty; use Build
  static absl::StatusOr<std::unique_ptr<DnnlPlan>> Build(const Graph& graph, Precision precision,
                                                         int batch, const dnnl::engine& engine,
                                                         WeightCache& weights);

  int batch() const { return batch_; }
  const std::vector<dnnl::memory::desc>& buffers() const { return buffers_; }
  const std::vector<std::size_t>& offsets() const { return offsets_; }  // into the arena
  std::size_t arena_bytes() const { return arena_bytes_; }
  std::size_t scratchpad_bytes() const { return scratchpad_bytes_; }
  const dnnl::memory::desc& user_input_md() const { return user_input_md_; }
  const std::vector<dnnl::memory::desc>& user_output_mds() const { return user_output_mds_; }
  const std::vector<Step>& steps() const { return steps_; }

 private:
  class Builder;

  int batch_ = 1;
  std::vector<dnnl::memory::desc> buffers_;
  std::vector<std::size_t> offsets_;
  std::size_t arena_bytes_ = 0;
  std::size_t scratchpad_bytes_ = 0;
  dnnl::memory::desc user_input_md_;
  std::vector<dnnl::memory::desc> user_output_mds_;
  std::vector<Step> steps_;
};

}  // namespace dog::engine::cpu

#endif  // DOG_CORE_ENGINE_CPU_DNNL_PLAN_H_
