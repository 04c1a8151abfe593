// The cuda backend's loaded model: the graph's weights packed once into device memory in the
// layouts cuDNN wants (KRSC filters, channels padded, grouped convolutions expanded to
// block-diagonal dense filters), plus the per-value physical shapes. Shared by every session.
#ifndef DOG_CORE_ENGINE_CUDA_CUDA_MODEL_H_
#define DOG_CORE_ENGINE_CUDA_CUDA_MODEL_H_

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/backend.h"
#include "core/engine/cuda/cuda_resources.h"
#include "core/engine/cuda/kernels.h"
#include "core/engine/graph.h"

namespace dog::engine::cuda {

struct PackedWeights {
  DeviceBuffer filter;  // conv: [Op][kh][kw][Cp]; deconv: [Cin_p][kh][kw][Cout_p]
  DeviceBuffer bias;    // [Op]
};

class CudaModel final : public Model {
 public:
  static absl::StatusOr<std::shared_ptr<const CudaModel>> Create(const ImportedModel& model,
                                                                 const LoadOptions& options);
  CudaModel(ModelInfo info, Graph graph, DevType type, int device)
      : Model(std::move(info)), graph_(std::move(graph)), type_(type), device_(device) {}

  absl::StatusOr<std::unique_ptr<Session>> CreateSession() const override;

  const Graph& graph() const { return graph_; }
  DevType type() const { return type_; }
  int device() const { return device_; }
  std::size_t element_bytes() const { return type_ == DevType::kF16 ? 2 : 4; }
  // Physical channel count of a value.
  int Padded(int channels) const {
    return type_ == DevType::kF16 ? (channels + 7) / 8 * 8 : channels;
  }
  const PackedWeights& weights(int node) const { return weights_[node]; }

 private:
  absl::Status Pack();

  Graph graph_;  // weights cleared after packing
  DevType type_;
  int device_;
  std::vector<PackedWeights> weights_;  // per node (empty for non-conv nodes)
};

}  // namespace dog::engine::cuda

#endif  // DOG_CORE_ENGINE_CUDA_CUDA_MODEL_H_
