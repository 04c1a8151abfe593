// check_replay_labels INPUT.dogrec RESULTS.dogrec [--expect-frames N]
//
// End-to-end checker for `dogctl replay --task baseline --out RESULTS`: every frame of INPUT must
// appear in RESULTS in order, with its grid record unchanged and followed by a result whose
// labels equal, bit for bit, the offline core ClassifyBaseline of the same grid with the default
// thresholds; the response must echo the frame's identity and report the default thresholds, and
// its object count must equal the offline DBSCAN clustering (default parameters) of those labels.
// Also fails when the recordings contain no dynamic cell at all (the check would be vacuous).
// Exit 0 when everything matches, 1 otherwise (each mismatch printed on stderr).
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "client/dogctl/frame_source.h"
#include "core/baseline/nuss_baseline.h"
#include "core/objects/objects.h"
#include "wire/grid_codec.h"

namespace {

// Counts and prints failures.
class Checker {
 public:
  void Fail(const std::string& message) {
    std::fprintf(stderr, "check_replay_labels: %s\n", message.c_str());
    ++failures_;
  }
  int failures() const { return failures_; }
  // Checks one frame; returns the number of dynamic cells found offline.
  uint64_t CheckFrame(const dog::dogctl::RawFrame& input, const dog::dogctl::RawFrame& output);

 private:
  int failures_ = 0;
};

uint64_t Checker::CheckFrame(const dog::dogctl::RawFrame& input,
                             const dog::dogctl::RawFrame& output) {
  const std::string where = absl::StrCat("frame ", input.frame_index, ": ");
  if (input.grid_payload != output.grid_payload) {
    Fail(where + "grid record in the results differs from the input");
    return 0;
  }
  auto parsed = dog::dogctl::ParseFrame(output);
  if (!parsed.ok()) {
    Fail(where + parsed.status().ToString());
    return 0;
  }
  if (!parsed->result.has_value()) {
    Fail(where + "no result record");
    return 0;
  }
  const dog::v1::InferenceResponse& result = *parsed->result;
  auto grid = dog::wire::GridFromProto(parsed->grid);
  if (!grid.ok()) {
    Fail(where + grid.status().ToString());
    return 0;
  }
  const dog::BaselineParams params;
  std::vector<uint8_t> expected(grid->cell_count());
  if (absl::Status s = dog::ClassifyBaseline(*grid, params, expected); !s.ok()) {
    Fail(where + s.ToString());
    return 0;
  }
  if (result.task() != dog::v1::TASK_BASELINE) Fail(where + "response task is not TASK_BASELINE");
  if (result.frame_index() != parsed->grid.frame_index() ||
      result.timestamp_us() != parsed->grid.timestamp_us()) {
    Fail(where + "response does not echo the frame index / timestamp");
  }
  if (result.rows() != parsed->grid.rows() || result.cols() != parsed->grid.cols()) {
    Fail(absl::StrCat(where, "response is ", result.rows(), "x", result.cols(), ", grid is ",
                      parsed->grid.rows(), "x", parsed->grid.cols()));
  }
  if (result.occupancy_threshold() != params.occupancy_threshold ||
      result.mahalanobis_threshold() != params.mahalanobis_threshold) {
    Fail(absl::StrCat(where, "response thresholds ", result.occupancy_threshold(), "/",
                      result.mahalanobis_threshold(), " are not the defaults ",
                      params.occupancy_threshold, "/", params.mahalanobis_threshold));
  }
  const std::string& labels = result.labels();
  if (labels.size() != expected.size()) {
    Fail(absl::StrCat(where, "labels have ", labels.size(), " bytes, expected ", expected.size()));
    return 0;
  }
  uint64_t mismatches = 0, dynamic = 0;
  std::size_t first = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    dynamic += expected[i] == static_cast<uint8_t>(dog::CellLabel::kDynamic);
    if (static_cast<uint8_t>(labels[i]) != expected[i]) {
      if (mismatches++ == 0) first = i;
    }
  }
  if (mismatches > 0) {
    const int cols = grid->cols();
    Fail(absl::StrCat(where, mismatches, " labels differ from ClassifyBaseline; first at (row ",
                      first / cols, ", col ", first % cols, "): got ",
                      static_cast<int>(static_cast<uint8_t>(labels[first])), ", expected ",
                      static_cast<int>(expected[first])));
  }
  auto clusters = dog::ClusterDynamicCells(grid->geometry(), expected, dog::ClusterParams{});
  if (!clusters.ok()) {
    Fail(where + clusters.status().ToString());
  } else {
    const auto objects = dog::ExtractObjects(*grid, *clusters);
    if (static_cast<std::size_t>(result.objects_size()) != objects.size()) {
      Fail(absl::StrCat(where, "response has ", result.objects_size(),
                        " objects, offline clustering finds ", objects.size()));
    }
  }
  return dynamic;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && argc != 5) {
    std::fprintf(stderr,
                 "usage: check_replay_labels INPUT.dogrec RESULTS.dogrec "
                 "[--expect-frames N]\n");
    return 2;
  }
  int64_t expect_frames = -1;
  if (argc == 5) {
    if (std::string(argv[3]) != "--expect-frames" || !absl::SimpleAtoi(argv[4], &expect_frames)) {
      std::fprintf(stderr, "check_replay_labels: --expect-frames: expected an integer\n");
      return 2;
    }
  }
  Checker checker;
  auto input = dog::dogctl::FrameSource::Open(argv[1]);
  auto output = dog::dogctl::FrameSource::Open(argv[2]);
  if (!input.ok() || !output.ok()) {
    std::fprintf(stderr, "check_replay_labels: %s\n",
                 (!input.ok() ? input.status() : output.status()).ToString().c_str());
    return 1;
  }
  if (!output->header().has_value() || output->header()->producer() != "dogctl replay") {
    checker.Fail("results file has no 'dogctl replay' header");
  }
  uint64_t frames = 0, dynamic = 0;
  while (true) {
    auto in = input->Next();
    auto out = output->Next();
    if (!in.ok() || !out.ok()) {
      checker.Fail((!in.ok() ? in.status() : out.status()).ToString());
      break;
    }
    if (!in->has_value() || !out->has_value()) {
      if (in->has_value()) checker.Fail(absl::StrCat("results end after ", frames, " frames"));
      if (out->has_value()) checker.Fail(absl::StrCat("results have more frames than the input"));
      break;
    }
    dynamic += checker.CheckFrame(**in, **out);
    ++frames;
  }
  if (expect_frames >= 0 && frames != static_cast<uint64_t>(expect_frames)) {
    checker.Fail(absl::StrCat("expected ", expect_frames, " frames, found ", frames));
  }
  if (frames == 0) checker.Fail("no frames");
  if (dynamic == 0)
    checker.Fail("no dynamic cell in any frame: the comparison would prove nothing");
  if (checker.failures() > 0) {
    std::fprintf(stderr, "check_replay_labels: %d failures over %llu frames\n", checker.failures(),
                 static_cast<unsigned long long>(frames));
    return 1;
  }
  std::printf("check_replay_labels: %llu frames, %llu dynamic cells, labels identical\n",
              static_cast<unsigned long long>(frames), static_cast<unsigned long long>(dynamic));
  return 0;
}
