// Conformance: every compiled backend x precision x committed fixture against
//   (a) the PyTorch reference outputs written by training/fixtures/make_fixtures.py, and
//   (b) OpenCV DNN (cv::dnn::readNetFromONNX) run on the same ONNX file in this process,
// and the frame path (encode, pad, network, crop, refine, labels, angle) against the host
// frame path fed by OpenCV's network output.
//
// Tolerances: |ours - ref| <= tol * max(|ref|, scale) per element, scale = the largest |ref| of
// the tensor (probabilities: 1), tol = 1e-4 for fp32, 1e-2 for bf16/fp16/tf32. Labels
// (P(dynamic) >= threshold) must be identical except where |P_ref - threshold| <= tol.
//
// The backends under test come from DOG_CONFORMANCE_BACKENDS (this file is compiled once for
// the CPU backends and once, labelled gpu, for cuda). A backend whose device is missing skips.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "core/engine/frame_path.h"
#include "core/engine/onnx_import.h"
#include "core/engine/registry.h"
#include "core/grid/grid.h"
#include "core/grid/plane_codec.h"
#include "gtest/gtest.h"
#include "opencv2/core.hpp"
#include "opencv2/dnn.hpp"
#include "tests/core/engine/npy.h"

#ifndef DOG_CONFORMANCE_BACKENDS
#define DOG_CONFORMANCE_BACKENDS "cpu"
#endif

namespace dog::engine {
namespace {

using testing::FixturePath;
using testing::NpyArray;
using testing::ReadNpy;

const char* const kFixtures[] = {"vgg_fcn32s",        "vgg_fcn16s",       "vgg_fcn8s",
                                 "alex_fcn32s",       "alex_fcn16s",      "alex_fcn4s",
                                 "vgg_fcn32s_orient", "vgg_fcn8s_orient", "alex_fcn4s_orient"};

std::vector<std::string> Backends() {
  std::vector<std::string> out;
  std::string list = DOG_CONFORMANCE_BACKENDS;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    if (comma > start) out.push_back(list.substr(start, comma - start));
    start = comma + 1;
  }
  return out;
}

float Tolerance(Precision p) { return p == Precision::kFp32 ? 1e-4f : 1e-2f; }

struct Mismatch {
  std::size_t count = 0;
  std::size_t first = 0;
  float worst = 0;  // largest |a - b| / max(|ref|, scale)
};

Mismatch Compare(const std::vector<float>& ours, const std::vector<float>& ref, float tol) {
  float scale = 0;
  for (float v : ref) scale = std::max(scale, std::fabs(v));
  scale = std::max(scale, 1e-6f);
  Mismatch m;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const float err = std::fabs(ours[i] - ref[i]) / std::max(std::fabs(ref[i]), scale);
    if (!(err <= tol)) {
      if (m.count++ == 0) m.first = i;
    }
    if (!(err <= m.worst)) m.worst = std::isnan(err) ? INFINITY : err;
  }
  return m;
}

// OpenCV DNN on the same file; returns the named outputs (NCHW float32) or an error string.
std::string RunOpenCv(const std::string& path, const std::vector<float>& input, int n, int h, int w,
                      const std::vector<std::string>& names,
                      std::vector<std::vector<float>>& outputs) {
  try {
    cv::dnn::Net net = cv::dnn::readNetFromONNX(path);
    const int sizes[] = {n, 3, h, w};
    cv::Mat blob(4, sizes, CV_32F, const_cast<float*>(input.data()));
    net.setInput(blob);
    std::vector<cv::Mat> mats;
    std::vector<cv::String> cv_names(names.begin(), names.end());
    net.forward(mats, cv_names);
    outputs.clear();
    for (const cv::Mat& m : mats) {
      const float* p = m.ptr<float>();
      outputs.emplace_back(p, p + m.total());
    }
  } catch (const cv::Exception& e) {
    return e.what();
  }
  return "";
}

Grid RandomGrid(int rows, int cols, uint32_t seed) {
  Grid g = *Grid::Create(GridGeometry{rows, cols, 0.15f, 0.0, 0.0});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f), v(-12.0f, 12.0f), var(0.0f, 4.0f);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const float occ = u(rng), fr = u(rng) * (1.0f - occ);
      g.at(Channel::kOccMass, r, c) = occ;
      g.at(Channel::kFreeMass, r, c) = fr;
      g.at(Channel::kVelX, r, c) = v(rng);
      g.at(Channel::kVelY, r, c) = v(rng);
      const float a = var(rng), b = var(rng);
      g.at(Channel::kVarVx, r, c) = a;
      g.at(Channel::kVarVy, r, c) = b;
      g.at(Channel::kCovVxy, r, c) = 0.5f * std::sqrt(a * b) * (2.0f * u(rng) - 1.0f);
    }
  }
  return g;
}

using Param = std::tuple<std::string, Precision, std::string>;

class ConformanceTest : public ::testing::TestWithParam<Param> {
 protected:
  void SetUp() override {
    const auto& [backend_name, precision, fixture] = GetParam();
    auto backend = CreateBackend(backend_name);
    if (!backend.ok() && backend.status().code() == absl::StatusCode::kUnavailable) {
      GTEST_SKIP() << backend.status();
    }
    ASSERT_TRUE(backend.ok()) << backend.status();
    backend_ = *std::move(backend);
    const BackendInfo info = backend_->Describe();
    if (std::find(info.precisions.begin(), info.precisions.end(), precision) ==
        info.precisions.end()) {
      GTEST_SKIP() << backend_name << " on " << info.device << " does not run "
                   << PrecisionName(precision);
    }
    path_ = FixturePath(fixture + "/model.onnx");
    auto imported = ImportOnnxFile(path_);
    ASSERT_TRUE(imported.ok()) << imported.status();
    imported_ = *std::move(imported);
    auto model = backend_->Load(imported_, LoadOptions{precision, 2, 0});
    ASSERT_TRUE(model.ok()) << model.status();
    model_ = *std::move(model);
    auto session = model_->CreateSession();
    ASSERT_TRUE(session.ok()) << session.status();
    session_ = *std::move(session);
    tol_ = Tolerance(precision);
  }

  std::unique_ptr<Backend> backend_;
  std::string path_;
  ImportedModel imported_;
  std::shared_ptr<const Model> model_;
  std::unique_ptr<Session> session_;
  float tol_ = 1e-4f;
};

TEST_P(ConformanceTest, NetworkMatchesPyTorchAndOpenCv) {
  const std::string& fixture = std::get<2>(GetParam());
  auto input = ReadNpy(FixturePath("input.npy"));
  ASSERT_TRUE(input.ok()) << input.status();
  const int n = static_cast<int>(input->shape[0]);
  const int h = static_cast<int>(input->shape[2]), w = static_cast<int>(input->shape[3]);
  std::vector<Tensor> outputs;
  ASSERT_TRUE(session_->Run(input->data, n, outputs).ok());
  const ModelInfo& info = model_->info();
  ASSERT_EQ(outputs.size(), info.output_names.size());

  std::vector<std::vector<float>> cv_out;
  const std::string cv_error = RunOpenCv(path_, input->data, n, h, w, info.output_names, cv_out);
  EXPECT_EQ(cv_error, "") << "OpenCV DNN 4.6 could not run " << fixture;

  for (std::size_t k = 0; k < outputs.size(); ++k) {
    SCOPED_TRACE(outputs[k].name);
    auto ref = ReadNpy(FixturePath(fixture + "/" + outputs[k].name + ".npy"));
    ASSERT_TRUE(ref.ok()) << ref.status();
    ASSERT_EQ(outputs[k].data.size(), ref->data.size());
    const Mismatch torch = Compare(outputs[k].data, ref->data, tol_);
    EXPECT_EQ(torch.count, 0u) << "vs PyTorch: worst relative error " << torch.worst
                               << ", first at " << torch.first << ": "
                               << outputs[k].data[torch.first] << " vs " << ref->data[torch.first];
    if (cv_error.empty()) {
      const Mismatch cv = Compare(outputs[k].data, cv_out[k], tol_);
      EXPECT_EQ(cv.count, 0u) << "vs OpenCV: worst relative error " << cv.worst;
      // The two references agree with each other (so a shared mistake in the file shows up).
      EXPECT_EQ(Compare(cv_out[k], ref->data, 1e-4f).count, 0u) << "OpenCV vs PyTorch";
    }
    if (static_cast<int>(k) == info.scores_output) {
      const int dyn = info.description.dynamic_class;
      const float thr = info.description.decision_threshold;
      const std::size_t plane = static_cast<std::size_t>(h) * w;
      int disagreements = 0;
      for (int b = 0; b < n; ++b) {
        for (std::size_t i = 0; i < plane; ++i) {
          const std::size_t at = (b * info.output_shapes[k].c + dyn) * plane + i;
          const float p_ref = ref->data[at], p = outputs[k].data[at];
          if ((p >= thr) != (p_ref >= thr) && std::fabs(p_ref - thr) > tol_) ++disagreements;
        }
      }
      EXPECT_EQ(disagreements, 0) << "labels differ away from the threshold";
    }
  }

  // Batch independence: sample 1 alone gives what it gave inside the batch.
  std::vector<Tensor> single;
  const std::size_t per = input->data.size() / n;
  ASSERT_TRUE(session_->Run(std::span(input->data).subspan(per, per), 1, single).ok());
  for (std::size_t k = 0; k < single.size(); ++k) {
    const std::size_t m = single[k].data.size();
    std::vector<float> in_batch(outputs[k].data.begin() + m, outputs[k].data.begin() + 2 * m);
    EXPECT_EQ(Compare(single[k].data, in_batch, tol_).count, 0u) << single[k].name;
  }
}

TEST_P(ConformanceTest, FramePathMatchesHostFramePathOnOpenCv) {
  const ModelInfo& info = model_->info();
  const ModelDescription& d = info.description;
  const Grid g0 = RandomGrid(d.rows, d.cols, 7), g1 = RandomGrid(d.rows, d.cols, 8);
  const Grid* grids[] = {&g0, &g1};
  FrameOptions options;
  std::vector<FrameResult> results;
  ASSERT_TRUE(session_->RunFrames(grids, options, results).ok());
  ASSERT_EQ(results.size(), 2u);

  const int h = info.input.h, w = info.input.w;
  const std::size_t per = static_cast<std::size_t>(info.input.elements());
  std::vector<float> input(2 * per);
  for (int b = 0; b < 2; ++b) {
    ASSERT_TRUE(
        EncodePadded(*grids[b], d.encoding, h, w, std::span(input).subspan(b * per, per)).ok());
  }
  std::vector<std::vector<float>> cv_out;
  const std::string cv_error = RunOpenCv(path_, input, 2, h, w, info.output_names, cv_out);
  ASSERT_EQ(cv_error, "") << "OpenCV DNN 4.6 could not run this fixture";
  for (int b = 0; b < 2; ++b) {
    SCOPED_TRACE(b);
    auto plane = [&](int output) -> std::span<const float> {
      if (output < 0) return {};
      const std::size_t size = static_cast<std::size_t>(info.output_shapes[output].elements());
      return std::span<const float>(cv_out[output]).subspan(b * size, size);
    };
    NetworkPlanes planes{plane(info.scores_output),
                         info.output_shapes[info.scores_output].c,
                         info.scores_are_probabilities,
                         plane(info.sin_output),
                         plane(info.cos_output),
                         h,
                         w};
    FrameResult want;
    Postprocess(planes, *grids[b], d, options, want);
    const FrameResult& got = results[b];
    ASSERT_EQ(got.rows, d.rows);
    ASSERT_EQ(got.cols, d.cols);
    EXPECT_EQ(Compare(got.dynamic_probability, want.dynamic_probability, tol_).count, 0u);
    int label_mismatch = 0, occupied = 0, dynamic = 0;
    for (std::size_t i = 0; i < want.labels.size(); ++i) {
      occupied += want.labels[i] != CellLabel::kFreeOrUnknown;
      dynamic += want.labels[i] == CellLabel::kDynamic;
      if (got.labels[i] != want.labels[i] &&
          std::fabs(want.dynamic_probability[i] - d.decision_threshold) > tol_) {
        ++label_mismatch;
      }
    }
    EXPECT_EQ(label_mismatch, 0);
    EXPECT_GT(occupied, 0);  // the random grid exercises both sides of the occupancy test
    EXPECT_LT(occupied, static_cast<int>(want.labels.size()));
    ASSERT_EQ(got.orientation.size(), want.orientation.size());
    int angle_mismatch = 0;
    for (std::size_t i = 0; i < want.orientation.size(); ++i) {
      const std::size_t src = (i / d.cols) * w + i % d.cols;
      const float s = planes.sin[src], c = planes.cos[src];
      if (std::hypot(s, c) < 0.1f) continue;  // the angle of a near-zero vector is noise
      float diff = std::fabs(got.orientation[i] - want.orientation[i]);
      diff = std::min(diff, 2.0f * std::numbers::pi_v<float> - diff);
      if (diff > 10.0f * tol_ / std::hypot(s, c)) ++angle_mismatch;
    }
    EXPECT_EQ(angle_mismatch, 0);
  }
}

// The grid `g` sent over the wire: each channel encoded as `dtypes[c]` and decoded again (the
// floats a server decodes), with the wire bytes kept as Grid::wire_planes when `keep`.
Grid ThroughTheWire(const Grid& g, const std::array<PlaneDtype, kNumChannels>& dtypes, bool keep) {
  Grid out = *Grid::Create(g.geometry());
  auto wire = std::make_shared<WirePlanes>();
  for (int c = 0; c < kNumChannels; ++c) {
    const Channel channel = static_cast<Channel>(c);
    const std::span<const float> values = g.plane(channel);
    AffineMap map;
    if (dtypes[c] == PlaneDtype::kUint8) {
      const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
      map = c <= 1 ? Uint8RangeFor(0.0f, 1.0f) : Uint8RangeFor(*lo, *hi);
    }
    std::string bytes = EncodePlane(values, dtypes[c], map.scale, map.offset);
    const WirePlaneView view{dtypes[c], bytes, map.scale, map.offset};
    EXPECT_TRUE(DecodePlane(view, "plane", out.plane(channel)).ok());
    wire->dtype[c] = dtypes[c];
    wire->scale[c] = map.scale;
    wire->offset[c] = map.offset;
    if (dtypes[c] != PlaneDtype::kFloat32) wire->bytes[c] = std::move(bytes);
  }
  if (keep) out.set_wire_planes(std::move(wire));
  return out;
}

// A backend that uploads wire planes (cuda: decoded on the device) must answer exactly as from
// the float planes decoded on the host — in a batch of one grid with and one without them, too.
TEST_P(ConformanceTest, WirePlanesGiveTheFloatPlanesAnswerBitForBit) {
  const ModelDescription& d = model_->info().description;
  constexpr auto U8 = PlaneDtype::kUint8, F16 = PlaneDtype::kFloat16, F32 = PlaneDtype::kFloat32;
  const std::array<PlaneDtype, kNumChannels> mixed = {U8, F16, U8, F16, U8, F16, F32};
  const std::array<PlaneDtype, kNumChannels> all_u8 = {U8, U8, U8, U8, U8, U8, U8};
  for (const auto& dtypes : {mixed, all_u8}) {
    const Grid a = RandomGrid(d.rows, d.cols, 11), b = RandomGrid(d.rows, d.cols, 12);
    const Grid a_wire = ThroughTheWire(a, dtypes, true),
               a_floats = ThroughTheWire(a, dtypes, false);
    const Grid b_wire = ThroughTheWire(b, dtypes, true),
               b_floats = ThroughTheWire(b, dtypes, false);
    ASSERT_NE(a_wire.wire_planes(), nullptr);
    ASSERT_EQ(a_floats.wire_planes(), nullptr);
    FrameOptions options;
    options.want_orientation = true;
    std::vector<FrameResult> want, got_wire, got_mixed;
    const Grid* floats[] = {&a_floats, &b_floats};
    const Grid* wired[] = {&a_wire, &b_wire};
    const Grid* half[] = {&a_floats, &b_wire};
    ASSERT_TRUE(session_->RunFrames(floats, options, want).ok());
    ASSERT_TRUE(session_->RunFrames(wired, options, got_wire).ok());
    ASSERT_TRUE(session_->RunFrames(half, options, got_mixed).ok());
    for (const auto* got : {&got_wire, &got_mixed}) {
      ASSERT_EQ(got->size(), 2u);
      for (int k = 0; k < 2; ++k) {
        SCOPED_TRACE(k);
        EXPECT_EQ((*got)[k].labels, want[k].labels);
        EXPECT_EQ((*got)[k].dynamic_probability, want[k].dynamic_probability);
        EXPECT_EQ((*got)[k].orientation, want[k].orientation);
      }
    }
  }
}

// The UINT8 probability a backend returns (the cuda backend quantises on the device) is the
// wire's UINT8 encoding of its float plane, bit for bit, and asking for one form only changes
// nothing else of the answer.
TEST_P(ConformanceTest, Uint8ProbabilityIsTheWireEncodingOfTheFloatPlane) {
  const ModelDescription& d = model_->info().description;
  const Grid g0 = RandomGrid(d.rows, d.cols, 21), g1 = RandomGrid(d.rows, d.cols, 22);
  const Grid* grids[] = {&g0, &g1};
  FrameOptions both;
  both.want_probability = true;
  both.want_probability_uint8 = true;
  std::vector<FrameResult> full, uint8_only, float_only;
  ASSERT_TRUE(session_->RunFrames(grids, both, full).ok());
  FrameOptions quantised = both;
  quantised.want_probability = false;
  ASSERT_TRUE(session_->RunFrames(grids, quantised, uint8_only).ok());
  FrameOptions floats = both;
  floats.want_probability_uint8 = false;
  ASSERT_TRUE(session_->RunFrames(grids, floats, float_only).ok());
  for (int b = 0; b < 2; ++b) {
    SCOPED_TRACE(b);
    const FrameResult& r = full[b];
    ASSERT_EQ(r.dynamic_probability.size(), g0.cell_count());
    const std::string want = EncodePlane(r.dynamic_probability, PlaneDtype::kUint8,
                                         kUnitIntervalUint8.scale, kUnitIntervalUint8.offset);
    ASSERT_EQ(r.dynamic_probability_uint8.size(), want.size());
    EXPECT_EQ(std::memcmp(r.dynamic_probability_uint8.data(), want.data(), want.size()), 0);
    EXPECT_EQ(uint8_only[b].dynamic_probability_uint8, r.dynamic_probability_uint8);
    EXPECT_EQ(uint8_only[b].labels, r.labels);
    EXPECT_EQ(uint8_only[b].orientation, r.orientation);
    if (!uint8_only[b].dynamic_probability.empty()) {  // a backend may fill it anyway (cpu)
      EXPECT_EQ(uint8_only[b].dynamic_probability, r.dynamic_probability);
    }
    EXPECT_TRUE(float_only[b].dynamic_probability_uint8.empty());
    EXPECT_EQ(float_only[b].dynamic_probability, r.dynamic_probability);
    EXPECT_EQ(float_only[b].labels, r.labels);
  }
}

std::vector<Param> Cases() {
  std::vector<Param> out;
  for (const std::string& backend : Backends()) {
    for (Precision p : {Precision::kFp32, Precision::kTf32, Precision::kBf16, Precision::kFp16}) {
      if (backend == "cpu" && (p == Precision::kTf32 || p == Precision::kFp16)) continue;
      if (backend == "cuda" && p == Precision::kBf16) continue;
      for (const char* f : kFixtures) out.emplace_back(backend, p, f);
    }
  }
  return out;
}

INSTANTIATE_TEST_SUITE_P(AllBackends, ConformanceTest, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<Param>& info) {
                           return std::get<0>(info.param) + "_" +
                                  PrecisionName(std::get<1>(info.param)) + "_" +
                                  std::get<2>(info.param);
                         });

}  // namespace
}  // namespace dog::engine
