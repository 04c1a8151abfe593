// dog_make_recording: writes a .dogrec of programmatic DOG frames for tests and demos, until the
// simulator provides real ones. The scene is tests/util MakeDemoScene(rows, cols, seed); on frame
// k (timestamp k * period) every moving box has advanced by velocity * time (rounded to whole
// cells, wrapping around the grid edges), static boxes and clutter stay put, and the noise is
// re-drawn per frame. Each grid record is followed by its ground truth (per-cell class from the
// builder's labels, heading of dynamic cells, one object per moving box).
//
//   dog_make_recording --out FILE.dogrec [--frames N] [--rows R] [--cols C] [--seed S]
//                      [--period-ms MS]
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/dogctl/flags.h"
#include "core/io/record_log.h"
#include "dog/v1/ground_truth.pb.h"
#include "dog/v1/recording.pb.h"
#include "tests/util/grid_builder.h"
#include "wire/grid_codec.h"

namespace {

using dog::testing::BoxSpec;
using dog::testing::GridBuilder;

constexpr float kCellSize = 0.15f;  // MakeDemoScene's cell size

int Wrap(int x, int lo, int hi) {
  const int period = hi - lo;
  return lo + ((x - lo) % period + period) % period;
}

bool IsMoving(const BoxSpec& box) { return box.label == dog::CellLabel::kDynamic && !box.clutter; }

struct Options {
  std::string out;
  int64_t frames = 20, rows = 128, cols = 128, seed = 1, period_ms = 100;
};

// One frame k: the grid and its ground truth.
absl::Status WriteFrame(const Options& o, const std::vector<BoxSpec>& boxes, int64_t k,
                        dog::io::RecordWriter& writer) {
  const int rows = static_cast<int>(o.rows), cols = static_cast<int>(o.cols);
  const double t_s = static_cast<double>(k * o.period_ms) / 1000.0;
  const double origin_x = -0.5 * cols * kCellSize, origin_y = 0.5 * rows * kCellSize;
  GridBuilder builder(rows, cols, kCellSize);
  builder.Origin(origin_x, origin_y)
      .Frame(k * o.period_ms * 1000, static_cast<uint64_t>(k), "dog_make_recording")
      .Ego(0.0, 0.0, 0.0)
      .Free();
  std::vector<float> heading(static_cast<std::size_t>(rows) * cols, 0.0f);
  dog::v1::GroundTruth truth;
  truth.set_frame_index(static_cast<uint64_t>(k));
  truth.set_rows(rows);
  truth.set_cols(cols);
  for (const BoxSpec& box : boxes) {
    int row0 = box.row0, col0 = box.col0;
    float box_heading = 0.0f;
    if (IsMoving(box)) {
      const double vx = box.values.vel_x, vy = box.values.vel_y;
      col0 = Wrap(col0 + static_cast<int>(std::lround(vx * t_s / kCellSize)), -box.cols, cols);
      row0 = Wrap(row0 - static_cast<int>(std::lround(vy * t_s / kCellSize)), -box.rows, rows);
      box_heading = static_cast<float>(std::atan2(vy, vx));
      dog::v1::GroundTruthObject* object = truth.add_objects();
      object->set_id(static_cast<uint32_t>(truth.objects_size()));
      object->set_object_class(dog::v1::OBJECT_CLASS_CAR);
      const double x_l = origin_x + col0 * kCellSize, x_r = x_l + box.cols * kCellSize;
      const double y_t = origin_y - row0 * kCellSize, y_b = y_t - box.rows * kCellSize;
      object->mutable_pose()->set_x_m(0.5 * (x_l + x_r));
      object->mutable_pose()->set_y_m(0.5 * (y_t + y_b));
      object->mutable_pose()->set_yaw_rad(box_heading);
      const bool along_x = std::abs(vx) >= std::abs(vy);
      object->set_length_m(static_cast<float>((along_x ? box.cols : box.rows) * kCellSize));
      object->set_width_m(static_cast<float>((along_x ? box.rows : box.cols) * kCellSize));
      object->mutable_velocity()->set_vx_mps(vx);
      object->mutable_velocity()->set_vy_mps(vy);
      for (auto [x, y] : {std::pair{x_l, y_b}, {x_r, y_b}, {x_r, y_t}, {x_l, y_t}}) {
        dog::v1::Point2D* p = object->add_footprint();
        p->set_x_m(x);
        p->set_y_m(y);
      }
      object->set_moving(true);
    }
    builder.AddBox(row0, col0, box.rows, box.cols, box.values, box.label);
    for (int r = std::max(0, row0); r < std::min(rows, row0 + box.rows); ++r) {
      for (int c = std::max(0, col0); c < std::min(cols, col0 + box.cols); ++c) {
        heading[static_cast<std::size_t>(r) * cols + c] = box_heading;
      }
    }
  }
  builder.Noise(dog::testing::NoiseSpec{.seed = static_cast<uint64_t>(o.seed) * 1000003u +
                                                static_cast<uint64_t>(k)});
  const dog::Grid grid = builder.Build();
  const std::vector<uint8_t>& labels = builder.labels();
  for (std::size_t i = 0; i < heading.size(); ++i) {
    if (labels[i] != static_cast<uint8_t>(dog::CellLabel::kDynamic)) heading[i] = 0.0f;
  }
  truth.set_cell_class(std::string(labels.begin(), labels.end()));
  dog::wire::SetPlane(heading, dog::PlaneDtype::kFloat32, truth.mutable_heading());

  if (absl::Status s = writer.Append(dog::io::RecordType::kGrid,
                                     dog::wire::GridToProto(grid).SerializeAsString());
      !s.ok()) {
    return s;
  }
  return writer.Append(dog::io::RecordType::kGroundTruth, truth.SerializeAsString());
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  dog::dogctl::FlagParser parser(
      "dog_make_recording",
      "Writes a .dogrec of programmatic DOG frames (the demo scene with moving objects "
      "advancing frame to frame) followed by their ground truth.");
  parser.AddString("out", "FILE.dogrec", "Recording to write", &o.out);
  parser.Require("out");
  parser.AddInt("frames", "N", "Number of frames", &o.frames, 1, 100000);
  parser.AddInt("rows", "R", "Grid rows", &o.rows, 32, dog::kMaxGridDim);
  parser.AddInt("cols", "C", "Grid columns", &o.cols, 32, dog::kMaxGridDim);
  parser.AddInt("seed", "S", "Scene and noise seed", &o.seed, 0, INT64_MAX);
  parser.AddInt("period-ms", "MS", "Time between frames", &o.period_ms, 1, 60000);
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (absl::Status s = parser.Parse(args); !s.ok()) return ReportUsageError(parser, s);
  if (parser.help_requested()) {
    std::fputs(parser.Usage().c_str(), stdout);
    return 0;
  }

  const std::vector<BoxSpec> boxes =
      dog::testing::MakeDemoScene(static_cast<int>(o.rows), static_cast<int>(o.cols),
                                  static_cast<uint64_t>(o.seed))
          .boxes();
  auto writer = dog::io::RecordWriter::Create(o.out);
  if (!writer.ok()) {
    std::fprintf(stderr, "dog_make_recording: %s\n", writer.status().ToString().c_str());
    return 1;
  }
  dog::v1::RecordingHeader header;
  header.set_format_version(1);
  header.set_producer("dog_make_recording");
  header.set_scenario("demo_moving");
  header.set_seed(static_cast<uint64_t>(o.seed));
  header.set_created_us(std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count());
  (*header.mutable_parameters())["rows"] = absl::StrCat(o.rows);
  (*header.mutable_parameters())["cols"] = absl::StrCat(o.cols);
  (*header.mutable_parameters())["frames"] = absl::StrCat(o.frames);
  (*header.mutable_parameters())["period_ms"] = absl::StrCat(o.period_ms);
  absl::Status status = writer->Append(dog::io::RecordType::kHeader, header.SerializeAsString());
  for (int64_t k = 0; status.ok() && k < o.frames; ++k) status = WriteFrame(o, boxes, k, *writer);
  if (status.ok()) status = writer->Close();
  if (!status.ok()) {
    std::fprintf(stderr, "dog_make_recording: %s\n", status.ToString().c_str());
    return 1;
  }
  std::printf("wrote %s: %lld frames of %lldx%lld cells\n", o.out.c_str(),
              static_cast<long long>(o.frames), static_cast<long long>(o.rows),
              static_cast<long long>(o.cols));
  return 0;
}
