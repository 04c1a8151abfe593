#include "client/dogctl/dataset_shard.h"

#include <cctype>
#include <cmath>
#include <optional>
#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"
#include "client/dogctl/frame_source.h"
#include "client/dogctl/output_files.h"
#include "client/dogctl/truth_planes.h"
#include "core/grid/derived.h"
#include "core/grid/plane_codec.h"
#include "dog/v1/grid.pb.h"
#include "dog/v1/ground_truth.pb.h"
#include "nlohmann/json.hpp"
#include "wire/grid_codec.h"

namespace dog::dogctl {
namespace {

template <typename T>
std::span<const std::byte> Bytes(const std::vector<T>& v) {
  return std::as_bytes(std::span<const T>(v));
}

// The open output arrays of one shard.
struct Streams {
  std::optional<NpyStream> planes, labels, heading, occupied;
  std::vector<NpyStream> inputs;

  absl::Status Close() {
    for (auto* s : {&planes, &labels, &heading, &occupied}) {
      if (absl::Status st = (*s)->Close(); !st.ok()) return st;
    }
    for (NpyStream& s : inputs) {
      if (absl::Status st = s.Close(); !st.ok()) return st;
    }
    return absl::OkStatus();
  }
};

absl::StatusOr<Streams> OpenStreams(const ShardSpec& spec, int64_t n, int64_t rows, int64_t cols) {
  Streams s;
  auto open = [&](const std::string& file, io::NpyDtype dtype,
                  std::vector<int64_t> shape) -> absl::StatusOr<NpyStream> {
    return NpyStream::Create(JoinPath(spec.folder, file), dtype, std::move(shape));
  };
  auto planes = open("planes.npy", io::NpyDtype::kFloat16, {n, kNumChannels, rows, cols});
  if (!planes.ok()) return planes.status();
  s.planes = *std::move(planes);
  auto labels = open("labels.npy", io::NpyDtype::kUint8, {n, rows, cols});
  if (!labels.ok()) return labels.status();
  s.labels = *std::move(labels);
  auto heading = open("heading.npy", io::NpyDtype::kFloat16, {n, rows, cols});
  if (!heading.ok()) return heading.status();
  s.heading = *std::move(heading);
  auto occupied = open("occupied.npy", io::NpyDtype::kUint8, {n, rows, cols});
  if (!occupied.ok()) return occupied.status();
  s.occupied = *std::move(occupied);
  for (const InputEncoding& e : spec.encodings) {
    auto input =
        open(EncodedInputFileName(e), io::NpyDtype::kUint8, {n, kEncodedChannels, rows, cols});
    if (!input.ok()) return input.status();
    s.inputs.push_back(*std::move(input));
  }
  return s;
}

// Rounds every plane of `grid` to float16 in place; returns the bit patterns, channel-major.
std::vector<uint16_t> RoundToHalf(Grid& grid) {
  std::vector<uint16_t> bits;
  bits.reserve(kNumChannels * grid.cell_count());
  for (int c = 0; c < kNumChannels; ++c) {
    for (float& v : grid.plane(static_cast<Channel>(c))) {
      const uint16_t h = FloatToHalf(v);
      bits.push_back(h);
      v = HalfToFloat(h);
    }
  }
  return bits;
}

absl::Status WriteFrame(const ShardSpec& spec, Grid& grid, const TruthPlanes& truth,
                        Streams& streams) {
  const std::size_t n = grid.cell_count();
  const std::vector<uint16_t> plane_bits = RoundToHalf(grid);
  if (absl::Status s = streams.planes->Append(Bytes(plane_bits)); !s.ok()) return s;
  if (absl::Status s = streams.labels->Append(Bytes(truth.labels)); !s.ok()) return s;
  std::vector<uint16_t> heading(n);
  for (std::size_t i = 0; i < n; ++i) heading[i] = FloatToHalf(truth.heading[i]);
  if (absl::Status s = streams.heading->Append(Bytes(heading)); !s.ok()) return s;
  std::vector<uint8_t> occupied(n);
  const auto occ = grid.plane(Channel::kOccMass), free = grid.plane(Channel::kFreeMass);
  for (std::size_t i = 0; i < n; ++i) {
    occupied[i] = PignisticOccupancy(occ[i], free[i]) >= spec.occupancy_threshold ? 1 : 0;
  }
  if (absl::Status s = streams.occupied->Append(Bytes(occupied)); !s.ok()) return s;
  std::vector<float> encoded(kEncodedChannels * n);
  std::vector<uint8_t> quantised(encoded.size());
  for (std::size_t k = 0; k < spec.encodings.size(); ++k) {
    InputEncoding e = spec.encodings[k];
    e.discretize_8bit = true;
    if (absl::Status s = EncodeInput(grid, e, encoded); !s.ok()) return s;
    // Discretised values are exactly k / 255; recover k.
    for (std::size_t i = 0; i < encoded.size(); ++i) {
      quantised[i] = static_cast<uint8_t>(std::lround(encoded[i] * 255.0f));
    }
    if (absl::Status s = streams.inputs[k].Append(Bytes(quantised)); !s.ok()) return s;
  }
  return absl::OkStatus();
}

// "car", "pedestrian", ...: the proto enum name without its OBJECT_CLASS_ prefix, lower case;
// "unknown" for a value this build does not know.
std::string ObjectClassName(v1::ObjectClass c) {
  std::string name = v1::ObjectClass_Name(c);
  if (name.empty()) return "unknown";
  constexpr std::string_view kPrefix = "OBJECT_CLASS_";
  if (name.starts_with(kPrefix)) name.erase(0, kPrefix.size());
  for (char& ch : name) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return name;
}

// One frame's ground-truth objects for objects.json, their footprints in cell coordinates of
// that frame's grid: (row, col) with the centre of cell (r, c) at (r, c), i.e.
// col = (x - origin.x) / cell - 0.5 and row = (origin.y - y) / cell - 0.5.
nlohmann::json FrameObjectsJson(const v1::DogGrid& grid, const v1::GroundTruth& truth,
                                uint64_t frame_index) {
  const GridGeometry geometry{.cell_size_m = grid.cell_size_m(),
                              .origin_x_m = grid.origin().x_m(),
                              .origin_y_m = grid.origin().y_m()};
  nlohmann::json objects = nlohmann::json::array();
  for (const v1::GroundTruthObject& o : truth.objects()) {
    nlohmann::json footprint = nlohmann::json::array();
    for (const v1::Point2D& p : o.footprint()) {
      footprint.push_back({geometry.RowAt(p.y_m()), geometry.ColAt(p.x_m())});
    }
    objects.push_back({{"id", o.id()},
                       {"class", ObjectClassName(o.object_class())},
                       {"moving", o.moving()},
                       {"speed_mps", std::hypot(o.velocity().vx_mps(), o.velocity().vy_mps())},
                       {"footprint_cells", footprint}});
  }
  return {{"frame_index", frame_index}, {"objects", objects}};
}

nlohmann::json MetaJson(const ShardSpec& spec, const ShardInfo& info) {
  nlohmann::json encodings = nlohmann::json::array();
  for (const InputEncoding& e : spec.encodings) {
    encodings.push_back({{"combination", e.combination},
                         {"range_t", ShortestDouble(e.range_t)},
                         {"file", EncodedInputFileName(e)}});
  }
  return {{"name", info.name},
          {"split", info.split},
          {"scenario", info.scenario},
          {"seed", info.seed},
          {"frames", info.frames},
          {"rows", info.rows},
          {"cols", info.cols},
          {"cell_size_m", ShortestDouble(info.cell_size_m)},
          {"source", spec.recording},
          {"occupancy_threshold", ShortestDouble(spec.occupancy_threshold)},
          {"channels", {"occ_mass", "free_mass", "vel_x", "vel_y", "var_vx", "var_vy", "cov_vxy"}},
          {"encodings", encodings}};
}

}  // namespace

std::string EncodedInputFileName(const InputEncoding& encoding) {
  return absl::StrCat("input_c", encoding.combination, "_t", encoding.range_t, ".npy");
}

absl::StatusOr<ShardInfo> WriteShard(const ShardSpec& spec, const std::function<void()>& on_frame) {
  for (const InputEncoding& e : spec.encodings) {
    if (absl::Status s = CheckEncoding(e); !s.ok()) return s;
  }
  auto scan = ScanRecording(spec.recording);
  if (!scan.ok()) return scan.status();
  if (scan->frames == 0) {
    return absl::FailedPreconditionError(absl::StrCat(spec.recording, ": no frames"));
  }
  auto source = FrameSource::Open(spec.recording);
  if (!source.ok()) return source.status();
  ShardInfo info;
  info.name = spec.name;
  info.split = spec.split;
  const auto& header = source->header();
  info.scenario = !spec.scenario.empty() ? spec.scenario : header ? header->scenario() : "";
  info.seed = spec.has_seed ? spec.seed : header ? header->seed() : 0;
  if (absl::Status s = EnsureDirectory(spec.folder); !s.ok()) return s;

  std::optional<Streams> streams;
  nlohmann::json frame_objects = nlohmann::json::array();
  while (true) {
    auto raw = source->Next();
    if (!raw.ok()) return raw.status();
    if (!raw->has_value()) break;
    auto frame = ParseFrame(**raw);
    if (!frame.ok()) return frame.status();
    const std::string where = absl::StrCat(spec.recording, ": frame ", frame->frame_index);
    auto grid = wire::GridFromProto(frame->grid);
    if (!grid.ok())
      return absl::Status(grid.status().code(), absl::StrCat(where, ": ", grid.status().message()));
    if (!frame->truth.has_value()) {
      return absl::FailedPreconditionError(
          absl::StrCat(where, ": no ground-truth record (a dataset needs labels for every frame)"));
    }
    if (!streams.has_value()) {
      info.rows = grid->rows();
      info.cols = grid->cols();
      info.cell_size_m = grid->geometry().cell_size_m;
      auto opened = OpenStreams(spec, static_cast<int64_t>(scan->frames), info.rows, info.cols);
      if (!opened.ok()) return opened.status();
      streams = *std::move(opened);
    } else if (grid->rows() != info.rows || grid->cols() != info.cols) {
      return absl::FailedPreconditionError(absl::StrCat(where, ": grid is ", grid->rows(), " x ",
                                                        grid->cols(), ", expected ", info.rows,
                                                        " x ", info.cols, " as the first frame"));
    }
    auto truth = TruthFromProto(*frame->truth, info.rows, info.cols);
    if (!truth.ok())
      return absl::DataLossError(absl::StrCat(where, ": ", truth.status().message()));
    if (absl::Status s = WriteFrame(spec, *grid, *truth, *streams); !s.ok()) return s;
    frame_objects.push_back(FrameObjectsJson(frame->grid, *frame->truth, frame->frame_index));
    ++info.frames;
    if (on_frame) on_frame();
  }
  if (absl::Status s = streams->Close(); !s.ok()) return s;
  if (absl::Status s =
          io::WriteFileAtomic(JoinPath(spec.folder, "objects.json"),
                              nlohmann::json{{"frames", frame_objects}}.dump(1) + "\n");
      !s.ok()) {
    return s;
  }
  if (absl::Status s = io::WriteFileAtomic(JoinPath(spec.folder, "meta.json"),
                                           MetaJson(spec, info).dump(2) + "\n");
      !s.ok()) {
    return s;
  }
  return info;
}

}  // namespace dog::dogctl
