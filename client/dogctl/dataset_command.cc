// dogctl dataset: recordings -> NPY shards for training (layout: dataset_shard.h).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/dogctl/commands.h"
#include "client/dogctl/dataset_manifest.h"
#include "client/dogctl/dataset_shard.h"
#include "client/dogctl/flags.h"
#include "client/dogctl/frame_source.h"
#include "client/dogctl/output_files.h"
#include "client/dogctl/progress.h"

namespace dog::dogctl {
namespace {

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "dogctl dataset: %s\n", status.ToString().c_str());
  return 1;
}

// "--encoding 1,2" x "--range 10,20" -> every combination.
absl::StatusOr<std::vector<InputEncoding>> ParseEncodings(const std::string& combos,
                                                          const std::string& ranges) {
  std::vector<InputEncoding> out;
  if (combos.empty()) {
    if (!ranges.empty()) return absl::InvalidArgumentError("--range: needs --encoding");
    return out;
  }
  std::vector<float> range_values;
  for (absl::string_view r : absl::StrSplit(ranges.empty() ? "20" : ranges, ',')) {
    float t = 0;
    if (!absl::SimpleAtof(r, &t) || !std::isfinite(t) || t <= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("--range: expected comma-separated numbers > 0, got '", ranges, "'"));
    }
    range_values.push_back(t);
  }
  for (absl::string_view c : absl::StrSplit(combos, ',')) {
    int k = 0;
    if (!absl::SimpleAtoi(c, &k) || k < 1 || k > 5) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--encoding: expected comma-separated input combinations 1..5, got '", combos, "'"));
    }
    for (float t : range_values) out.push_back(InputEncoding{k, t, true});
  }
  return out;
}

absl::StatusOr<std::string> ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open '", path, "'"));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Writes one shard per input on `threads` worker threads. The shards come back in input order;
// on failure the error of the first failing input (in input order) and nothing else. Shards
// are independent files, so a worker only shares the progress counter.
absl::StatusOr<std::vector<ShardInfo>> WriteShards(const std::vector<ShardSpec>& specs, int threads,
                                                   ProgressReporter& progress) {
  std::vector<absl::StatusOr<ShardInfo>> results(specs.size(), absl::CancelledError("not written"));
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex progress_mu;
  uint64_t done = 0;
  auto work = [&] {
    for (size_t i = next++; i < specs.size() && !failed; i = next++) {
      results[i] = WriteShard(specs[i], [&] {
        std::lock_guard<std::mutex> lock(progress_mu);
        progress.Update(++done);
      });
      if (!results[i].ok()) failed = true;
    }
  };
  {
    std::vector<std::jthread> workers;
    for (int t = 1; t < threads; ++t) workers.emplace_back(work);
    work();
  }
  progress.Finish(done);
  std::vector<ShardInfo> shards;
  for (auto& r : results) {
    if (!r.ok() && !absl::IsCancelled(r.status())) return r.status();
  }
  for (auto& r : results) {
    if (!r.ok()) return r.status();
    shards.push_back(*std::move(r));
  }
  return shards;
}

}  // namespace

int RunDatasetCommand(std::span<const std::string> args) {
  std::string manifest, out, encodings, ranges, split = "train";
  double occupancy = kDefaultOccupancyThreshold;
  int64_t threads = std::max(1u, std::thread::hardware_concurrency());
  FlagParser parser(
      "dogctl dataset",
      "Turns recordings with ground truth into the NPY shards that training/dogtrain reads: one "
      "folder per recording (planes.npy float16 [N,7,H,W], labels.npy, heading.npy, "
      "occupied.npy, meta.json, objects.json (ground-truth objects per frame), optional "
      "input_c{K}_t{T}.npy uint8 [N,3,H,W]) and "
      "manifest.json. Usage: dogctl dataset RECORDINGS... --out DIR, or dogctl dataset "
      "--manifest MANIFEST.json --out DIR (splits from the simulator's dataset manifest).");
  parser.AddString("manifest", "MANIFEST.json",
                   "Simulator dataset manifest (dogsim dataset); recordings and splits from it",
                   &manifest);
  parser.AddString("out", "DIR", "Dataset directory to write", &out);
  parser.Require("out");
  parser.AddString("split", "NAME",
                   "Split of RECORDINGS given on the command line (train, validation, test)",
                   &split);
  parser.AddString("encoding", "K[,K...]",
                   "Also write thesis input combinations K (1..5), 8-bit discretised", &encodings);
  parser.AddString("range", "T[,T...]", "Ranges [-T, T] of the encoded inputs (default 20)",
                   &ranges);
  parser.AddDouble("occupancy-threshold", "P", "BetP(O) from which occupied.npy is 1", &occupancy,
                   0.0, 1.0);
  parser.AddInt("threads", "N", "Recordings sharded in parallel (default: the CPU count)", &threads,
                1, 256);
  const SplitArgs split_args = SplitPositionals(args, {});
  if (absl::Status s = parser.Parse(split_args.flags); !s.ok()) return ReportUsageError(parser, s);
  if (parser.help_requested()) {
    std::fputs(parser.Usage().c_str(), stdout);
    std::fputs(
        "\nArguments:\n  RECORDINGS...\n      Recordings (.dogrec with ground truth), "
        "unless --manifest is given\n",
        stdout);
    return 0;
  }
  const std::vector<std::string>& recordings = split_args.positionals;
  if (manifest.empty() == recordings.empty()) {
    return ReportUsageError(
        parser, absl::InvalidArgumentError("expected either RECORDINGS... or --manifest, not both "
                                           "and not neither"));
  }
  auto training_split = TrainingSplitName(split, "--split");
  if (!training_split.ok()) return ReportUsageError(parser, training_split.status());
  auto encoding_list = ParseEncodings(encodings, ranges);
  if (!encoding_list.ok()) return ReportUsageError(parser, encoding_list.status());

  absl::StatusOr<std::vector<DatasetInput>> inputs;
  if (!manifest.empty()) {
    auto text = ReadText(manifest);
    if (!text.ok()) return Fail(text.status());
    inputs = ParseSimManifest(*text, manifest);
  } else {
    inputs = InputsFromPaths(recordings, *training_split);
  }
  if (!inputs.ok()) return Fail(inputs.status());

  uint64_t total = 0;
  for (const DatasetInput& input : *inputs) {
    auto frames = CountFrames(input.path);
    if (!frames.ok()) return Fail(frames.status());
    total += *frames;
  }
  if (absl::Status s = EnsureDirectory(out); !s.ok()) return Fail(s);
  std::vector<ShardSpec> specs;
  for (const DatasetInput& input : *inputs) {
    ShardSpec& spec = specs.emplace_back();
    spec.recording = input.path;
    spec.folder = JoinPath(out, input.name);
    spec.name = input.name;
    spec.split = input.split;
    spec.scenario = input.scenario;
    spec.has_seed = input.has_seed;
    spec.seed = input.seed;
    spec.occupancy_threshold = static_cast<float>(occupancy);
    spec.encodings = *encoding_list;
  }
  ProgressReporter progress(stderr, IsTerminal(stderr), "dataset", total);
  auto shards =
      WriteShards(specs, static_cast<int>(std::min<int64_t>(threads, specs.size())), progress);
  if (!shards.ok()) return Fail(shards.status());
  if (absl::Status s = io::WriteFileAtomic(
          JoinPath(out, "manifest.json"),
          DatasetManifestJson(*shards, *encoding_list, static_cast<float>(occupancy), manifest));
      !s.ok()) {
    return Fail(s);
  }
  std::printf("wrote %s: %zu recordings, %llu frames\n", out.c_str(), shards->size(),
              static_cast<unsigned long long>(total));
  return 0;
}

}  // namespace dog::dogctl
