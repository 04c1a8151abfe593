#include "core/engine/cuda/cuda_model.h"

#include <cuda_fp16.h>

#include <cstring>

#include "absl/strings/str_cat.h"
#include "core/engine/cuda/cuda_check.h"

namespace dog::engine::cuda {
namespace {

absl::Status Upload(const std::vector<float>& host, DevType type, DeviceBuffer& out) {
  const std::size_t bytes = host.size() * (type == DevType::kF16 ? 2 : 4);
  DOG_RETURN_IF_ERROR(DeviceBuffer::Allocate(bytes, out));
  if (bytes == 0) return absl::OkStatus();
  if (type == DevType::kF16) {
    std::vector<__half> h(host.size());
    for (std::size_t i = 0; i < host.size(); ++i) h[i] = __float2half_rn(host[i]);
    DOG_CUDA_RETURN_IF_ERROR(cudaMemcpy(out.get(), h.data(), bytes, cudaMemcpyHostToDevice));
  } else {
    DOG_CUDA_RETURN_IF_ERROR(cudaMemcpy(out.get(), host.data(), bytes, cudaMemcpyHostToDevice));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status CudaModel::Pack() {
  weights_.resize(graph_.nodes.size());
  for (std::size_t i = 0; i < graph_.nodes.size(); ++i) {
    Node& n = graph_.nodes[i];
    if (n.op != OpType::kConv && n.op != OpType::kConvTranspose) continue;
    const bool conv = n.op == OpType::kConv;
    const int cin = graph_.shape(n.inputs[0]).c, cout = n.out_channels, g = n.group;
    const int kh = n.kernel[0], kw = n.kernel[1];
    const int cin_p = Padded(cin), cout_p = Padded(cout);
    // Physical filter: conv [cout_p][kh][kw][cin_p]; deconv [cin_p][kh][kw][cout_p].
    const int outer = conv ? cout_p : cin_p, inner = conv ? cin_p : cout_p;
    std::vector<float> filter(static_cast<std::size_t>(outer) * kh * kw * inner, 0.0f);
    const int cin_g = cin / g, cout_g = cout / g;
    for (int o = 0; o < cout; ++o) {
      const int group = o / cout_g;
      for (int cl = 0; cl < cin_g; ++cl) {
        const int ci = group * cin_g + cl;
        for (int y = 0; y < kh; ++y) {
          for (int x = 0; x < kw; ++x) {
            // ONNX Conv [cout][cin_g][kh][kw]; ConvTranspose [cin][cout_g][kh][kw].
            const float v =
                conv ? n.weights[((static_cast<std::size_t>(o) * cin_g + cl) * kh + y) * kw + x]
                     : n.weights[((static_cast<std::size_t>(ci) * cout_g + (o - group * cout_g)) *
                                      kh +
                                  y) *
                                     kw +
                                 x];
            const int a = conv ? o : ci, b = conv ? ci : o;
            filter[((static_cast<std::size_t>(a) * kh + y) * kw + x) * inner + b] = v;
          }
        }
      }
    }
    std::vector<float> bias(cout_p, 0.0f);
    for (int o = 0; o < cout && !n.bias.empty(); ++o) bias[o] = n.bias[o];
    DOG_RETURN_IF_ERROR(Upload(filter, type_, weights_[i].filter));
    DOG_RETURN_IF_ERROR(Upload(bias, type_, weights_[i].bias));
    n.weights.clear();
    n.weights.shrink_to_fit();
  }
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const CudaModel>> CudaModel::Create(const ImportedModel& model,
                                                                   const LoadOptions& options) {
  if (options.precision == Precision::kBf16) {
    return absl::InvalidArgumentError("the cuda backend runs fp32, tf32 and fp16, not bf16");
  }
  if (options.max_batch < 1 || options.max_batch > 64) {
    return absl::InvalidArgumentError("max_batch must be in 1..64");
  }
  for (const Node& n : model.graph.nodes) {
    if ((n.op == OpType::kConv || n.op == OpType::kConvTranspose) &&
        (n.pads[0] != n.pads[2] || n.pads[1] != n.pads[3])) {
      return absl::UnimplementedError(
          absl::StrCat(OpTypeName(n.op), " node '", n.name, "': cuDNN needs symmetric padding"));
    }
  }
  DOG_CUDA_RETURN_IF_ERROR(cudaSetDevice(options.device));
  const DevType type = options.precision == Precision::kFp16 ? DevType::kF16 : DevType::kF32;
  ModelInfo info = ModelInfo::From(model, "cuda", options);
  info.uploads_wire_planes = true;  // RunFrames decodes UINT8 / FLOAT16 planes on the device
  auto out = std::make_shared<CudaModel>(std::move(info), model.graph, type, options.device);
  DOG_RETURN_IF_ERROR(out->Pack());
  return std::shared_ptr<const CudaModel>(std::move(out));
}

}  // namespace dog::engine::cuda
