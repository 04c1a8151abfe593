// Engine and frame-path latency per model x backend x precision x batch, with the peers measured
// in the same run: OpenCV DNN (same ONNX file) and, when built with LibTorch, the same weights
// as TorchScript. Prints a table of ratios (peer time / our time) at the end.
//
// Models: every <dir>/*/model.onnx under $DOG_BENCH_MODELS (default bench-models), written by
//   python3 training/fixtures/make_fixtures.py --bench --out bench-models
// Environment: DOG_BENCH_BATCHES (default "1"), DOG_BENCH_BACKENDS (default: all compiled),
// DOG_BENCH_ITERATIONS (default 5), DOG_BENCH_PEERS=0 to leave the CPU peers out (GPU runs),
// DOG_BENCH_DEVICE_REPEATS (default 10: runs per device/... figure), DOG_BENCH_PRECISIONS (e.g.
// "fp16,tf32"; default: every precision of each backend).
//
// Sessions that implement Session::TimeOnDevice (cuda, cpu) also get device/... rows: device
// time only (no host copies), the figure comparable with PyTorch's device time
// (bench/engine/torch_peer.py --ours reads this program's --benchmark_out JSON); their counters
// give the frame path's device time and the two copies, and a per-step table of device times is
// printed after the run.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "bench/engine/peers.h"
#include "core/engine/onnx_import.h"
#include "core/engine/registry.h"
#include "core/grid/grid.h"

namespace dog::engine::bench {
namespace {

std::string Env(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? v : fallback;
}

Grid SyntheticGrid(int rows, int cols) {
  Grid g = *Grid::Create(GridGeometry{rows, cols, 0.15f, 0, 0});
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const float occ = u(rng);
      g.at(Channel::kOccMass, r, c) = occ;
      g.at(Channel::kFreeMass, r, c) = (1 - occ) * u(rng);
      g.at(Channel::kVelX, r, c) = 10 * u(rng) - 5;
      g.at(Channel::kVelY, r, c) = 10 * u(rng) - 5;
      g.at(Channel::kVarVx, r, c) = u(rng);
      g.at(Channel::kVarVy, r, c) = u(rng);
    }
  }
  return g;
}

struct Loaded {
  std::string name;
  std::string path;
  std::shared_ptr<ImportedModel> imported;
};

// The last TimeOnDevice result of one device/... row, printed after the run.
struct DeviceProfile {
  std::string tag;
  DeviceTimes times;
};

// Keeps models, sessions and inputs alive for the registered benchmark lambdas.
struct Fixtures {
  std::vector<std::shared_ptr<DeviceProfile>> profiles;
  std::vector<Loaded> models;
  std::vector<std::shared_ptr<const Model>> loaded;
  std::vector<std::shared_ptr<Session>> sessions;
  std::vector<std::shared_ptr<std::vector<float>>> inputs;
  std::vector<std::shared_ptr<Grid>> grids;
};

void Register(Fixtures& f, int iterations) {
  const int repeats = std::max(1, std::atoi(Env("DOG_BENCH_DEVICE_REPEATS", "10").c_str()));
  const std::string dir = Env("DOG_BENCH_MODELS", "bench-models");
  if (std::filesystem::is_directory(dir)) {
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      const auto onnx = entry.path() / "model.onnx";
      if (!std::filesystem::exists(onnx)) continue;
      auto imported = ImportOnnxFile(onnx.string());
      if (!imported.ok()) {
        std::fprintf(stderr, "skip %s: %s\n", onnx.c_str(), imported.status().ToString().c_str());
        continue;
      }
      f.models.push_back({entry.path().filename().string(), onnx.string(),
                          std::make_shared<ImportedModel>(*std::move(imported))});
    }
  }
  std::sort(f.models.begin(), f.models.end(),
            [](const Loaded& a, const Loaded& b) { return a.name < b.name; });
  if (f.models.empty()) std::fprintf(stderr, "no models under %s (see the header)\n", dir.c_str());
  std::vector<int> batches;
  for (auto b : absl::StrSplit(Env("DOG_BENCH_BATCHES", "1"), ',')) {
    batches.push_back(std::atoi(std::string(b).c_str()));
  }
  std::vector<std::string> backends = CompiledBackends();
  if (const std::string only = Env("DOG_BENCH_BACKENDS", ""); !only.empty()) {
    backends = absl::StrSplit(only, ',');
  }
  absl::flat_hash_set<std::string> precisions;  // empty: every precision of the backend
  for (auto p : absl::StrSplit(Env("DOG_BENCH_PRECISIONS", ""), ',', absl::SkipEmpty())) {
    precisions.insert(std::string(p));
  }
  for (const Loaded& m : f.models) {
    const ModelDescription& d = m.imported->description;
    const Shape in = m.imported->graph.shape(m.imported->graph.input);
    const int max_batch = *std::max_element(batches.begin(), batches.end());
    // Random values in the encodings' range [0, 1]: a constant input could run faster than
    // real data (uniform activations, branch-free ReLU, compressible memory traffic).
    auto input = std::make_shared<std::vector<float>>(max_batch * in.elements());
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (float& v : *input) v = unit(rng);
    auto grid = std::make_shared<Grid>(SyntheticGrid(d.rows, d.cols));
    f.inputs.push_back(input);
    f.grids.push_back(grid);
    const double gmac = m.imported->graph.MacsPerSample() * 1e-9;
    for (const std::string& backend_name : backends) {
      auto backend = CreateBackend(backend_name);
      if (!backend.ok()) {
        std::fprintf(stderr, "skip backend %s: %s\n", backend_name.c_str(),
                     backend.status().ToString().c_str());
        continue;
      }
      for (Precision p : (*backend)->Describe().precisions) {
        if (!precisions.empty() && !precisions.contains(PrecisionName(p))) continue;
        auto model = (*backend)->Load(*m.imported, LoadOptions{p, max_batch, 0});
        if (!model.ok()) continue;
        auto session = (*model)->CreateSession();
        if (!session.ok()) continue;
        f.loaded.push_back(*model);
        std::shared_ptr<Session> s = *std::move(session);
        {  // warm-up: first touch of every buffer, lazy initialisation in the libraries
          std::vector<Tensor> out;
          (void)s->Run(std::span(*input).first(max_batch * in.elements()), max_batch, out);
        }
        f.sessions.push_back(s);
        // One probe per session: a backend either implements device timing or does not.
        const bool timed = s->TimeOnDevice(1, 1).ok();
        for (int b : batches) {
          const std::string tag =
              absl::StrCat(m.name, "/b", b, "/", backend_name, "-", PrecisionName(p));
          benchmark::RegisterBenchmark(
              ("engine/" + tag).c_str(),
              [s, input, b, in, gmac](benchmark::State& st) {
                std::vector<Tensor> out;
                for (auto _ : st) {
                  auto status = s->Run(std::span(*input).first(b * in.elements()), b, out);
                  if (!status.ok()) st.SkipWithError(status.ToString().c_str());
                }
                st.counters["GMAC/s"] =
                    benchmark::Counter(gmac * b, benchmark::Counter::kIsIterationInvariantRate);
              })
              ->Unit(benchmark::kMillisecond)
              ->Iterations(iterations)
              ->UseRealTime();
          benchmark::RegisterBenchmark(("frame/" + tag).c_str(),
                                       [s, grid, b](benchmark::State& st) {
                                         std::vector<const Grid*> grids(b, grid.get());
                                         std::vector<FrameResult> results;
                                         for (auto _ : st) {
                                           auto status =
                                               s->RunFrames(grids, FrameOptions{}, results);
                                           if (!status.ok())
                                             st.SkipWithError(status.ToString().c_str());
                                         }
                                       })
              ->Unit(benchmark::kMillisecond)
              ->Iterations(iterations)
              ->UseRealTime();
          if (!timed) continue;
          auto profile = std::make_shared<DeviceProfile>();
          profile->tag = tag;
          f.profiles.push_back(profile);
          benchmark::RegisterBenchmark(("device/" + tag).c_str(),
                                       [s, b, repeats, profile](benchmark::State& st) {
                                         for (auto _ : st) {
                                           auto times = s->TimeOnDevice(b, repeats);
                                           if (!times.ok()) {
                                             st.SkipWithError(times.status().ToString().c_str());
                                             break;
                                           }
                                           profile->times = *std::move(times);
                                           st.SetIterationTime(profile->times.engine_ms * 1e-3);
                                         }
                                         const DeviceTimes& t = profile->times;
                                         st.counters["frame_ms"] = t.frame_ms;
                                         st.counters["upload_ms"] = t.upload_ms;
                                         st.counters["download_ms"] = t.download_ms;
                                       })
              ->Unit(benchmark::kMillisecond)
              ->Iterations(1)
              ->UseManualTime();
        }
      }
    }
    if (Env("DOG_BENCH_PEERS", "1") == "0") continue;
    for (const auto& peer : MakePeers(m.path, in.c, in.h, in.w)) {
      for (int b : batches) {
        std::shared_ptr<Peer> p = peer;
        (void)p->Run(input->data(), b);  // warm-up
        benchmark::RegisterBenchmark(
            absl::StrCat("engine/", m.name, "/b", b, "/", p->name()).c_str(),
            [p, input, b, in](benchmark::State& st) {
              for (auto _ : st) {
                if (auto status = p->Run(input->data(), b); !status.ok()) {
                  st.SkipWithError(status.ToString().c_str());
                }
              }
            })
            ->Unit(benchmark::kMillisecond)
            ->Iterations(iterations)
            ->UseRealTime();
      }
    }
  }
}

// Collects every run's time and prints, per model and batch, each peer's time over ours. With
// --benchmark_repetitions a benchmark's time is the median of its repetitions (its "median"
// aggregate, or the median of the repetitions when aggregates are not reported); the other
// aggregates (mean, stddev, cv) are not times of a run and are left out.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      const std::string& name = r.run_name.function_name;
      if (r.run_type == Run::RT_Aggregate) {
        if (r.aggregate_name == "median") medians_[name] = r.GetAdjustedRealTime();
      } else if (!r.error_occurred) {
        repetitions_[name].push_back(r.GetAdjustedRealTime());
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    // name = kind/model/bN/impl
    std::map<std::string, std::map<std::string, double>> groups;
    for (const auto& [name, t] : Times()) {
      std::vector<std::string> parts = absl::StrSplit(name, '/');
      if (parts.size() < 4 || parts[0] != "engine") continue;
      groups[parts[1] + "/" + parts[2]][parts[3]] = t;
    }
    std::printf("\nRatios (peer time / dogserve time; > 1 means dogserve is faster):\n");
    for (const auto& [group, impls] : groups) {
      for (const auto& [ours, t_ours] : impls) {
        if (ours.rfind("cpu-", 0) != 0 && ours.rfind("cuda-", 0) != 0) continue;
        for (const auto& [peer, t_peer] : impls) {
          if (peer.rfind("cpu-", 0) == 0 || peer.rfind("cuda-", 0) == 0) continue;
          std::printf("  %-28s %-10s vs %-14s %7.2fx  (%.2f ms vs %.2f ms)\n", group.c_str(),
                      ours.c_str(), peer.c_str(), t_peer / t_ours, t_ours, t_peer);
        }
      }
    }
  }

 private:
  // One time per benchmark: the median aggregate where there is one, else the median of the
  // repetitions (the upper one of an even count).
  std::map<std::string, double> Times() const {
    std::map<std::string, double> times = medians_;
    for (auto [name, values] : repetitions_) {
      if (times.contains(name) || values.empty()) continue;
      std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
      times[name] = values[values.size() / 2];
    }
    return times;
  }

  std::map<std::string, double> medians_;
  std::map<std::string, std::vector<double>> repetitions_;
};

// Per node: device milliseconds and share of the nodes' sum, for every device/... row.
void PrintNodeTables(const std::vector<std::shared_ptr<DeviceProfile>>& profiles) {
  for (const auto& p : profiles) {
    const DeviceTimes& t = p->times;
    if (t.nodes.empty()) continue;
    double sum = 0;
    for (const auto& n : t.nodes) sum += n.ms;
    std::printf(
        "\nDevice time per node, %s (nodes alone %.3f ms; engine graph %.3f ms; frame graph %.3f "
        "ms; upload %.3f ms; download %.3f ms):\n",
        p->tag.c_str(), sum, t.engine_ms, t.frame_ms, t.upload_ms, t.download_ms);
    for (const auto& n : t.nodes) {
      std::printf("  %-28s %-14s %9.4f ms %5.1f %%\n", n.name.c_str(), n.op.c_str(), n.ms,
                  sum > 0 ? 100 * n.ms / sum : 0.0);
    }
  }
}

}  // namespace
}  // namespace dog::engine::bench

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  dog::engine::bench::Fixtures fixtures;
  const int iterations =
      std::max(1, std::atoi(dog::engine::bench::Env("DOG_BENCH_ITERATIONS", "5").c_str()));
  dog::engine::bench::Register(fixtures, iterations);
  dog::engine::bench::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  dog::engine::bench::PrintNodeTables(fixtures.profiles);
  benchmark::Shutdown();
  return 0;
}
