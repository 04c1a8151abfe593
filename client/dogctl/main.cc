// dogctl: command-line client of dogserve. `dogctl --help` lists the subcommands.
#include <cstdio>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "client/dogctl/commands.h"
#include "client/dogctl/flags.h"

namespace {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(std::span<const std::string>);
};

constexpr Command kCommands[] = {
    {"replay", "Send a recording's frames to a server; summary and optional results file",
     &dog::dogctl::RunReplayCommand},
    {"render", "Render one frame of a recording as a PNG (DOG colour coding)",
     &dog::dogctl::RunRenderCommand},
    {"bench", "Load and latency test: concurrency sweep, Poisson rates, replay deadline misses",
     &dog::dogctl::RunBenchCommand},
    {"label", "Pre-label a recording for CVAT / Label Studio; 'label import' reads labels back",
     &dog::dogctl::RunLabelCommand},
    {"eval", "Evaluate models and the baseline against ground truth (ROC, AUC, F1, headings)",
     &dog::dogctl::RunEvalCommand},
    {"dataset", "Turn recordings with ground truth into NPY shards for training",
     &dog::dogctl::RunDatasetCommand},
};

void PrintUsage(std::FILE* out) {
  std::fprintf(out, "Usage: dogctl <command> [args] [flags]\n\nCommands:\n");
  for (const Command& c : kCommands) std::fprintf(out, "  %-8s %s\n", c.name, c.summary);
  std::fprintf(out, "\nRun 'dogctl <command> --help' for a command's flags.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    PrintUsage(stderr);
    return dog::dogctl::kExitUsage;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    PrintUsage(stdout);
    return 0;
  }
  const std::vector<std::string> args(argv + 2, argv + argc);
  for (const Command& c : kCommands) {
    if (name == c.name) return c.run(args);
  }
  std::fprintf(stderr, "dogctl: error: unknown command '%s'\n", name.c_str());
  PrintUsage(stderr);
  return dog::dogctl::kExitUsage;
}
