// dogctl eval: served models and the Nuss baseline against recordings' ground truth.
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_split.h"
#include "client/dog_client.h"
#include "client/dogctl/client_flags.h"
#include "client/dogctl/commands.h"
#include "client/dogctl/eval_report.h"
#include "client/dogctl/eval_runner.h"
#include "client/dogctl/flags.h"
#include "client/dogctl/frame_source.h"
#include "client/dogctl/output_files.h"
#include "client/dogctl/progress.h"

namespace dog::dogctl {
namespace {

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "dogctl eval: %s\n", status.ToString().c_str());
  return 1;
}

}  // namespace

int RunEvalCommand(std::span<const std::string> args) {
  std::string out, models = "baseline";
  double occupancy = kDefaultOccupancyThreshold, decision = 0.5, mahalanobis = 3.0, fast = 2.0;
  int64_t every = 1;
  ClientFlags client_flags;
  FlagParser parser(
      "dogctl eval",
      "Evaluates served models and the Nuss baseline against the ground truth of recordings, "
      "as the thesis does (§5.1, §5.2): only cells the DOG marks occupied count. Reports ROC "
      "(PNG) and AUC, accuracy, precision, recall and F1 of the dynamic class at each method's "
      "threshold, and per-object heading errors, overall and per scenario family, as a table, "
      "DIR/report.json and DIR/report.html. Usage: dogctl eval RECORDINGS... --out DIR");
  parser.AddString("out", "DIR", "Report directory", &out);
  parser.Require("out");
  parser.AddString("models", "LIST",
                   "Comma-separated methods: 'baseline' and/or served model names", &models);
  parser.AddDouble("occupancy-threshold", "P", "BetP(O) from which a cell is occupied (evaluated)",
                   &occupancy, 0.0, 1.0);
  parser.AddDouble("decision-threshold", "P",
                   "CNN probability threshold (default: each model's own)", &decision, 0.0, 1.0);
  parser.AddDouble("mahalanobis-threshold", "M", "Baseline threshold (default: the server's)",
                   &mahalanobis, 0.0, 1e6);
  parser.AddDouble("fast-speed", "MPS",
                   "Heading errors also for objects whose true speed (the ground truth's) is "
                   "above this",
                   &fast, 0.0, 1e3);
  parser.AddInt("every", "N", "Evaluate every N-th frame", &every, 1, 1 << 30);
  AddClientFlags(parser, &client_flags);
  const SplitArgs split = SplitPositionals(args, {});
  if (absl::Status s = parser.Parse(split.flags); !s.ok()) return ReportUsageError(parser, s);
  if (parser.help_requested()) {
    std::fputs(parser.Usage().c_str(), stdout);
    std::fputs("\nArguments:\n  RECORDINGS...\n      Recordings with ground truth\n", stdout);
    return 0;
  }
  if (split.positionals.empty()) {
    return ReportUsageError(parser, absl::InvalidArgumentError("missing argument RECORDINGS..."));
  }
  std::vector<std::string> names = absl::StrSplit(models, ',', absl::SkipEmpty());
  if (names.empty()) {
    return ReportUsageError(parser, absl::InvalidArgumentError("--models: empty list"));
  }
  auto client = client::DogClient::Connect(client_flags.server, ToClientOptions(client_flags));
  if (!client.ok()) return Fail(client.status());
  auto methods = ResolveMethods(*client, names);
  if (!methods.ok()) return Fail(methods.status());

  EvalRunSettings settings;
  settings.recordings = split.positionals;
  settings.methods = *std::move(methods);
  settings.occupancy_threshold = static_cast<float>(occupancy);
  if (parser.IsSet("decision-threshold")) settings.decision_threshold = decision;
  if (parser.IsSet("mahalanobis-threshold")) settings.mahalanobis_threshold = mahalanobis;
  settings.every = static_cast<uint64_t>(every);
  uint64_t total = 0;
  for (const std::string& r : settings.recordings) {
    auto frames = CountFrames(r);
    if (!frames.ok()) return Fail(frames.status());
    total += *frames;
  }
  eval::Evaluation evaluation(eval::EvalSettings{static_cast<float>(occupancy), fast});
  ProgressReporter progress(stderr, IsTerminal(stderr), "eval", total);
  absl::Status status = RunEvaluation(*client, settings, evaluation, progress);
  progress.Finish(total);
  if (status.ok()) status = WriteEvalReport(evaluation, settings, out);
  if (!status.ok()) return Fail(status);
  std::fputs(EvalTable(evaluation, settings).c_str(), stdout);
  std::printf("report: %s\n", JoinPath(out, "report.html").c_str());
  return 0;
}

}  // namespace dog::dogctl
