#include "core/engine/cpu/dnnl_backend.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/engine/cpu/dnnl_plan.h"
#include "core/engine/frame_path.h"
#include "oneapi/dnnl/dnnl.hpp"

namespace dog::engine::cpu {
namespace {

const char* IsaName(dnnl::cpu_isa isa) {
  switch (isa) {
    case dnnl::cpu_isa::avx512_core_amx:
      return "avx512_core_amx";
    case dnnl::cpu_isa::avx512_core_bf16:
      return "avx512_core_bf16";
    case dnnl::cpu_isa::avx512_core_vnni:
      return "avx512_core_vnni";
    case dnnl::cpu_isa::avx512_core:
      return "avx512_core";
    case dnnl::cpu_isa::avx2_vnni:
      return "avx2_vnni";
    case dnnl::cpu_isa::avx2:
      return "avx2";
    case dnnl::cpu_isa::avx:
      return "avx";
    case dnnl::cpu_isa::sse41:
      return "sse41";
    default:
      return "other";
  }
}

// 64-byte aligned byte buffer (RAII).
struct FreeDeleter {
  void operator()(void* p) const { std::free(p); }
};
using AlignedBytes = std::unique_ptr<std::byte, FreeDeleter>;
AlignedBytes AllocateAligned(std::size_t bytes) {
  const std::size_t size = std::max<std::size_t>(64, (bytes + 63) / 64 * 64);
  return AlignedBytes(static_cast<std::byte*>(std::aligned_alloc(64, size)));
}

class DnnlModel final : public Model {
 public:
  DnnlModel(ModelInfo info, dnnl::engine engine, std::vector<std::unique_ptr<DnnlPlan>> plans)
      : Model(std::move(info)), engine_(std::move(engine)), plans_(std::move(plans)) {}

  absl::StatusOr<std::unique_ptr<Session>> CreateSession() const override;

  const dnnl::engine& engine() const { return engine_; }
  const DnnlPlan& plan(int batch) const { return *plans_[batch - 1]; }
  int max_batch() const { return static_cast<int>(plans_.size()); }

 private:
  dnnl::engine engine_;
  std::vector<std::unique_ptr<DnnlPlan>> plans_;  // index batch - 1
};

// Executable form of one plan inside a session: memory objects over the session's arena and
// the argument map of every step.
struct Bound {
  std::vector<std::unordered_map<int, dnnl::memory>> args;  // per step
  dnnl::memory input;
  std::vector<dnnl::memory> outputs;
};

class DnnlSession final : public Session {
 public:
  explicit DnnlSession(const DnnlModel& model) : model_(model), stream_(model.engine()) {}

  absl::Status Init();
  absl::Status Run(std::span<const float> input, int batch, std::vector<Tensor>& outputs) override;
  absl::Status RunFrames(std::span<const Grid* const> grids, const FrameOptions& options,
                         std::vector<FrameResult>& results) override;
  absl::StatusOr<DeviceTimes> TimeOnDevice(int batch, int repeats) override;

 private:
  const DnnlModel& model_;
  dnnl::stream stream_;
  AlignedBytes arena_;
  AlignedBytes scratchpad_;
  std::vector<Bound> bound_;  // index batch - 1
  std::vector<float> frame_input_;
  std::vector<Tensor> frame_outputs_;
};

absl::Status DnnlSession::Init() {
  std::size_t arena = 0, scratch = 0;
  for (int b = 1; b <= model_.max_batch(); ++b) {
    arena = std::max(arena, model_.plan(b).arena_bytes());
    scratch = std::max(scratch, model_.plan(b).scratchpad_bytes());
  }
  arena_ = AllocateAligned(arena);
  scratchpad_ = AllocateAligned(scratch);
  if (!arena_ || !scratchpad_) {
    return absl::ResourceExhaustedError(
        absl::StrCat("cannot allocate ", arena + scratch, " bytes for a cpu session"));
  }
  const dnnl::engine& eng = model_.engine();
  try {
    for (int b = 1; b <= model_.max_batch(); ++b) {
      const DnnlPlan& plan = model_.plan(b);
      Bound bound;
      std::vector<dnnl::memory> buffers;
      for (std::size_t i = 0; i < plan.buffers().size(); ++i) {
        buffers.emplace_back(plan.buffers()[i], eng, arena_.get() + plan.offsets()[i]);
      }
      bound.input = dnnl::memory(plan.user_input_md(), eng, nullptr);
      for (const auto& md : plan.user_output_mds()) bound.outputs.emplace_back(md, eng, nullptr);
      for (const Step& step : plan.steps()) {
        std::unordered_map<int, dnnl::memory> args;
        for (const auto& [arg, ref] : step.args) {
          if (ref.buffer == kUserInput) {
            args[arg] = bound.input;
          } else if (ref.buffer < 0) {
            args[arg] = bound.outputs[-2 - ref.buffer];
          } else if (ref.view) {
            args[arg] = dnnl::memory(ref.view_md, eng, buffers[ref.buffer].get_data_handle());
          } else {
            args[arg] = buffers[ref.buffer];
          }
        }
        for (const auto& [arg, mem] : step.constants) args[arg] = mem;
        if (step.uses_scratchpad) {
          const dnnl::memory::desc md({static_cast<dnnl::memory::dim>(plan.scratchpad_bytes())},
                                      dnnl::memory::data_type::u8, dnnl::memory::format_tag::x);
          args[DNNL_ARG_SCRATCHPAD] = dnnl::memory(md, eng, scratchpad_.get());
        }
        bound.args.push_back(std::move(args));
      }
      bound_.push_back(std::move(bound));
    }
  } catch (const dnnl::error& e) {
    return absl::InternalError(absl::StrCat("oneDNN session setup failed: ", e.what()));
  }
  return absl::OkStatus();
}

absl::Status DnnlSession::Run(std::span<const float> input, int batch,
                              std::vector<Tensor>& outputs) {
  const ModelInfo& info = model_.info();
  if (absl::Status s = CheckRunArguments(info, input, batch); !s.ok()) return s;
  outputs.resize(info.output_names.size());
  Bound& bound = bound_[batch - 1];
  const DnnlPlan& plan = model_.plan(batch);
  try {
    bound.input.set_data_handle(const_cast<float*>(input.data()));
    for (std::size_t k = 0; k < outputs.size(); ++k) {
      const Shape& s = info.output_shapes[k];
      Tensor& t = outputs[k];
      t.name = info.output_names[k];
      t.n = batch;
      t.c = s.c;
      t.h = s.h;
      t.w = s.w;
      t.data.resize(static_cast<std::size_t>(batch) * s.elements());
      bound.outputs[k].set_data_handle(t.data.data());
    }
    for (std::size_t i = 0; i < plan.steps().size(); ++i) {
      ExecuteStep(plan.steps()[i], stream_, bound.args[i]);
    }
    stream_.wait();
  } catch (const dnnl::error& e) {
    return absl::InternalError(absl::StrCat("oneDNN execution failed: ", e.what()));
  }
  return absl::OkStatus();
}

absl::StatusOr<DeviceTimes> DnnlSession::TimeOnDevice(int batch, int repeats) {
  const ModelInfo& info = model_.info();
  if (absl::Status s = CheckTimeArguments(info, batch, repeats); !s.ok()) return s;
  // The session's own input buffer (whatever the last RunFrames encoded, zeros before).
  const std::size_t elements = static_cast<std::size_t>(batch) * info.input.elements();
  if (frame_input_.size() < elements) frame_input_.resize(elements, 0.0f);
  const std::span<const float> input = std::span(frame_input_).first(elements);
  using Clock = std::chrono::steady_clock;
  auto millis = [](Clock::duration d) {
    return std::chrono::duration<double, std::milli>(d).count();
  };
  if (absl::Status s = Run(input, batch, frame_outputs_); !s.ok()) return s;  // binds, warms
  DeviceTimes times;
  const Clock::time_point start = Clock::now();
  for (int r = 0; r < repeats; ++r) {
    if (absl::Status s = Run(input, batch, frame_outputs_); !s.ok()) return s;
  }
  times.engine_ms = millis(Clock::now() - start) / repeats;
  const DnnlPlan& plan = model_.plan(batch);
  Bound& bound = bound_[batch - 1];  // still bound to `input` and frame_outputs_ by Run
  try {
    for (std::size_t i = 0; i < plan.steps().size(); ++i) {
      const Step& step = plan.steps()[i];
      Clock::duration total{};
      for (int r = 0; r < repeats; ++r) {
        const Clock::time_point t0 = Clock::now();
        ExecuteStep(step, stream_, bound.args[i]);
        stream_.wait();
        total += Clock::now() - t0;
      }
      times.nodes.push_back(
          {step.name, absl::StrCat(StepKindName(step), " ", step.impl), millis(total) / repeats});
    }
  } catch (const dnnl::error& e) {
    return absl::InternalError(absl::StrCat("oneDNN execution failed: ", e.what()));
  }
  return times;
}

absl::Status DnnlSession::RunFrames(std::span<const Grid* const> grids, const FrameOptions& options,
                                    std::vector<FrameResult>& results) {
  const ModelInfo& info = model_.info();
  if (absl::Status s = CheckFrameArguments(info, grids, options); !s.ok()) return s;
  const int batch = static_cast<int>(grids.size());
  const std::size_t per = static_cast<std::size_t>(info.input.elements());
  frame_input_.resize(batch * per);
  for (int b = 0; b < batch; ++b) {
    if (absl::Status s = EncodePadded(*grids[b], info.description.encoding, info.input.h,
                                      info.input.w, std::span(frame_input_).subspan(b * per, per));
        !s.ok()) {
      return s;
    }
  }
  if (absl::Status s = Run(frame_input_, batch, frame_outputs_); !s.ok()) return s;
  results.resize(batch);
  for (int b = 0; b < batch; ++b) {
    auto sample = [&](int output) -> std::span<const float> {
      if (output < 0) return {};
      const Tensor& t = frame_outputs_[output];
      const std::size_t n = static_cast<std::size_t>(t.c) * t.h * t.w;
      return std::span<const float>(t.data).subspan(b * n, n);
    };
    NetworkPlanes planes;
    planes.scores = sample(info.scores_output);
    planes.classes = info.output_shapes[info.scores_output].c;
    planes.are_probabilities = info.scores_are_probabilities;
    planes.sin = sample(info.sin_output);
    planes.cos = sample(info.cos_output);
    planes.height = info.input.h;
    planes.width = info.input.w;
    Postprocess(planes, *grids[b], info.description, options, results[b]);
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<Session>> DnnlModel::CreateSession() const {
  auto session = std::make_unique<DnnlSession>(*this);
  if (absl::Status s = session->Init(); !s.ok()) return s;
  return session;
}

class DnnlBackend final : public Backend {
 public:
  BackendInfo Describe() const override {
    BackendInfo info;
    info.name = "cpu";
    const dnnl_version_t* v = dnnl_version();
    info.device = absl::StrCat("x86-64 ", IsaName(dnnl::get_effective_cpu_isa()), ", oneDNN ",
                               v->major, ".", v->minor, ".", v->patch,
                               CpuHasNativeBf16() ? ", native bf16" : ", no native bf16");
    info.precisions = {Precision::kFp32};
    if (CpuHasNativeBf16()) info.precisions.push_back(Precision::kBf16);
    return info;
  }

  absl::StatusOr<std::shared_ptr<const Model>> Load(const ImportedModel& model,
                                                    const LoadOptions& options) const override {
    if (options.precision != Precision::kFp32 &&
        !(options.precision == Precision::kBf16 && CpuHasNativeBf16())) {
      return absl::InvalidArgumentError(
          absl::StrCat("the cpu backend runs fp32", CpuHasNativeBf16() ? " and bf16" : "",
                       " on this machine, not ", PrecisionName(options.precision)));
    }
    if (options.max_batch < 1 || options.max_batch > 64) {
      return absl::InvalidArgumentError("max_batch must be in 1..64");
    }
    if (options.device != 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("device ", options.device,
                       ": the cpu backend has one device (0); its sessions share "
                       "the host's cores"));
    }
    try {
      dnnl::engine engine(dnnl::engine::kind::cpu, 0);
      WeightCache weights;
      std::vector<std::unique_ptr<DnnlPlan>> plans;
      for (int b = 1; b <= options.max_batch; ++b) {
        auto plan = DnnlPlan::Build(model.graph, options.precision, b, engine, weights);
        if (!plan.ok()) return plan.status();
        plans.push_back(*std::move(plan));
      }
      return std::make_shared<DnnlModel>(ModelInfo::From(model, "cpu", options), engine,
                                         std::move(plans));
    } catch (const dnnl::error& e) {
      return absl::InternalError(absl::StrCat("oneDNN: ", e.what()));
    }
  }
};

}  // namespace

bool CpuHasNativeBf16() {
  const auto isa = static_cast<unsigned>(dnnl::get_effective_cpu_isa());
  const auto bf16 = static_cast<unsigned>(dnnl_cpu_isa_avx512_core_bf16);
  const auto amx = static_cast<unsigned>(dnnl_cpu_isa_avx512_core_amx);
  return (isa & bf16) == bf16 || (isa & amx) == amx;
}

std::unique_ptr<Backend> CreateDnnlBackend() { return std::make_unique<DnnlBackend>(); }

}  // namespace dog::engine::cpu
