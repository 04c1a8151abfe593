// dogsim: synthetic DOG recordings with ground truth.
//   dogsim generate --scenario NAME --seed S --frames N --out FILE.dogrec [options]
//   dogsim dataset --out DIR [--dtype float16 --frames N --train-seeds K --val-seeds K --test-seeds
//   K
//                  --base-seed S --scenarios a,b] [options]
//   dogsim report [--frames N --seed S --scenarios a,b --images DIR] [options]
//   dogsim list
// Options: --rows --cols --cell-size --particles --newborn --ps --pb --beams --range
//          --range-noise --dropout --spurious --porous-scale --threads --warmup-frames
//          --scene-warmup --dynamic-speed --margin
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "sim/dogsim/dataset.h"
#include "sim/dogsim/report.h"
#include "sim/scene/scenarios.h"

namespace {

using dog::sim::SimulatorConfig;

constexpr char kUsage[] =
    "usage:\n"
    "  dogsim generate --scenario NAME --seed S --frames N --out FILE.dogrec\n"
    "                  [--dtype float32|float16|uint8 (default float32)] [options]\n"
    "  dogsim dataset --out DIR [--dtype float32|float16|uint8 (default float16)] [--frames N] "
    "[--train-seeds K] [--val-seeds K] [--test-seeds K]\n"
    "                 [--base-seed S] [--scenarios a,b,...] [options]\n"
    "  dogsim report [--frames N] [--seed S] [--scenarios a,b,...] [--images DIR] [options]\n"
    "  dogsim list\n"
    "options: --rows R --cols C --cell-size M --particles N --newborn N --ps P --pb P\n"
    "         --beams N --range M --range-noise M --dropout P --spurious P --porous-scale X\n"
    "         --threads T --warmup-frames N --scene-warmup S --dynamic-speed V --margin M\n";

int Fail(const std::string& msg) {
  std::fprintf(stderr, "dogsim: %s\n%s", msg.c_str(), kUsage);
  return 2;
}

struct Args {
  std::string command;
  std::map<std::string, std::string> flags;
};

bool Parse(int argc, char** argv, Args* args, std::string* err) {
  if (argc < 2) {
    *err = "missing command";
    return false;
  }
  args->command = argv[1];
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0) {
      *err = absl::StrCat("unexpected argument '", a, "'");
      return false;
    }
    a = a.substr(2);
    if (auto eq = a.find('='); eq != std::string::npos) {
      args->flags[a.substr(0, eq)] = a.substr(eq + 1);
    } else if (i + 1 < argc) {
      args->flags[a] = argv[++i];
    } else {
      *err = absl::StrCat("flag --", a, " needs a value");
      return false;
    }
  }
  return true;
}

// Typed flag access; records the first error.
class Flags {
 public:
  explicit Flags(std::map<std::string, std::string> f) : flags_(std::move(f)) {}
  template <typename T>
  void Get(const std::string& name, T* out) {
    auto it = flags_.find(name);
    if (it == flags_.end()) return;
    used_.push_back(name);
    bool ok;
    if constexpr (std::is_same_v<T, std::string>) {
      *out = it->second;
      ok = true;
    } else if constexpr (std::is_floating_point_v<T>) {
      double v;
      ok = absl::SimpleAtod(it->second, &v);
      *out = static_cast<T>(v);
    } else {
      int64_t v;
      ok = absl::SimpleAtoi(it->second, &v);
      *out = static_cast<T>(v);
    }
    if (!ok && error_.empty()) error_ = absl::StrCat("bad value '", it->second, "' for --", name);
  }
  std::string Unused() const {
    for (const auto& [k, v] : flags_) {
      if (std::find(used_.begin(), used_.end(), k) == used_.end()) return k;
    }
    return "";
  }
  const std::string& error() const { return error_; }

 private:
  std::map<std::string, std::string> flags_;
  std::vector<std::string> used_;
  std::string error_;
};

void ReadConfig(Flags& f, SimulatorConfig* c) {
  f.Get("scenario", &c->scenario);
  f.Get("seed", &c->seed);
  f.Get("rows", &c->rows);
  f.Get("cols", &c->cols);
  f.Get("cell-size", &c->cell_size_m);
  f.Get("particles", &c->filter.persistent_particles);
  f.Get("newborn", &c->filter.newborn_particles);
  f.Get("ps", &c->filter.persistence_prob);
  f.Get("pb", &c->filter.birth_prob);
  f.Get("beams", &c->lidar.beams);
  f.Get("range", &c->lidar.max_range_m);
  f.Get("range-noise", &c->lidar.range_noise_m);
  f.Get("dropout", &c->lidar.dropout_prob);
  f.Get("spurious", &c->lidar.spurious_prob);
  f.Get("porous-scale", &c->lidar.porous_scale);
  f.Get("threads", &c->threads);
  f.Get("warmup-frames", &c->filter_warmup_frames);
  f.Get("scene-warmup", &c->scene_warmup_s);
  f.Get("dynamic-speed", &c->truth.dynamic_speed_mps);
  f.Get("margin", &c->truth.footprint_margin_m);
}

std::vector<std::string> Families(const std::string& list) {
  std::vector<std::string> out;
  if (list.empty()) {
    for (const auto& f : dog::sim::ScenarioFamilies()) out.push_back(f.name);
  } else {
    out = absl::StrSplit(list, ',', absl::SkipEmpty());
  }
  return out;
}

// "float32" | "float16" | "uint8" -> dtype; false for anything else.
bool ParseDtype(const std::string& s, dog::PlaneDtype* out) {
  if (s == "float32")
    *out = dog::PlaneDtype::kFloat32;
  else if (s == "float16")
    *out = dog::PlaneDtype::kFloat16;
  else if (s == "uint8")
    *out = dog::PlaneDtype::kUint8;
  else
    return false;
  return true;
}

int RunGenerate(Flags& f) {
  SimulatorConfig c;
  int frames = 100;
  std::string out, dtype_name = "float32";
  dog::PlaneDtype dtype = dog::PlaneDtype::kFloat32;
  ReadConfig(f, &c);
  f.Get("dtype", &dtype_name);
  if (!ParseDtype(dtype_name, &dtype)) return Fail("--dtype must be float32, float16 or uint8");
  f.Get("frames", &frames);
  f.Get("out", &out);
  if (!f.error().empty()) return Fail(f.error());
  if (!f.Unused().empty()) return Fail(absl::StrCat("unknown flag --", f.Unused()));
  if (out.empty()) return Fail("generate needs --out FILE.dogrec");
  if (frames < 1) return Fail("--frames must be >= 1");
  absl::Status s = dog::sim::GenerateRecording(
      c, frames, out,
      [&](int i, int n, double fps) {
        std::fprintf(stderr, "\r%s seed %llu: frame %d/%d (%.1f frames/s)", c.scenario.c_str(),
                     static_cast<unsigned long long>(c.seed), i, n, fps);
        if (i == n) std::fprintf(stderr, "\n");
      },
      dtype);
  if (!s.ok()) {
    std::fprintf(stderr, "\ndogsim: %s\n", s.ToString().c_str());
    return 1;
  }
  std::printf("wrote %s (%d frames)\n", out.c_str(), frames);
  return 0;
}

int RunDataset(Flags& f) {
  dog::sim::DatasetOptions o;
  std::string scen, dtype_name = "float16";
  ReadConfig(f, &o.base);
  f.Get("dtype", &dtype_name);
  if (!ParseDtype(dtype_name, &o.dtype)) return Fail("--dtype must be float32, float16 or uint8");
  f.Get("out", &o.out_dir);
  f.Get("frames", &o.frames);
  f.Get("train-seeds", &o.train_seeds);
  f.Get("val-seeds", &o.val_seeds);
  f.Get("test-seeds", &o.test_seeds);
  f.Get("base-seed", &o.base_seed);
  f.Get("scenarios", &scen);
  if (!f.error().empty()) return Fail(f.error());
  if (!f.Unused().empty()) return Fail(absl::StrCat("unknown flag --", f.Unused()));
  if (o.out_dir.empty()) return Fail("dataset needs --out DIR");
  if (!scen.empty()) o.scenarios = Families(scen);
  absl::Status s = dog::sim::WriteDataset(o, [](int r, int nr, int i, int n) {
    std::fprintf(stderr, "\rrecording %d/%d: frame %d/%d   ", r + 1, nr, i, n);
  });
  std::fprintf(stderr, "\n");
  if (!s.ok()) {
    std::fprintf(stderr, "dogsim: %s\n", s.ToString().c_str());
    return 1;
  }
  std::printf("wrote dataset %s (manifest.json)\n", o.out_dir.c_str());
  return 0;
}

int RunReport(Flags& f) {
  SimulatorConfig c;
  int frames = 60;
  std::string scen, images;
  ReadConfig(f, &c);
  f.Get("frames", &frames);
  f.Get("scenarios", &scen);
  f.Get("images", &images);
  if (!f.error().empty()) return Fail(f.error());
  if (!f.Unused().empty()) return Fail(absl::StrCat("unknown flag --", f.Unused()));
  std::printf(
      "| family | seed | frames | occupied cells/frame | dynamic fraction | acc@3 | prec@3 | "
      "rec@3 | best m | acc | prec | rec | F1 | FP veg/struct/parked/other | FN slow/VRU | "
      "frames/s |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& fam : Families(scen)) {
    c.scenario = fam;
    const std::string panel = images.empty() ? "" : absl::StrCat(images, "/", fam, ".png");
    absl::StatusOr<dog::sim::QualityReport> r =
        dog::sim::EvaluateScenario(c, frames, panel, frames - 1);
    if (!r.ok()) {
      std::fprintf(stderr, "dogsim: %s\n", r.status().ToString().c_str());
      return 1;
    }
    std::printf(
        "| %s | %llu | %d | %.0f | 1:%.0f (%.2f%%) | %.3f | %.3f | %.3f | %.2f | %.3f | %.3f | "
        "%.3f | %.3f | %.0f/%.0f/%.0f/%.0f %% | %.0f/%.0f %% | %.1f |\n",
        fam.c_str(), static_cast<unsigned long long>(r->seed), r->frames,
        r->occupied_cells_per_frame,
        r->dynamic_fraction > 0 ? (1.0 - r->dynamic_fraction) / r->dynamic_fraction : 0.0,
        100.0 * r->dynamic_fraction, r->at_default.accuracy(), r->at_default.precision(),
        r->at_default.recall(), r->best_threshold, r->at_best.accuracy(), r->at_best.precision(),
        r->at_best.recall(), r->at_best.f1(), 100 * r->fp_vegetation, 100 * r->fp_structure,
        100 * r->fp_parked, 100 * r->fp_other, 100 * r->fn_slow, 100 * r->fn_vru, r->frames_per_s);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  std::string err;
  if (!Parse(argc, argv, &args, &err)) return Fail(err);
  Flags flags(args.flags);
  if (args.command == "generate") return RunGenerate(flags);
  if (args.command == "dataset") return RunDataset(flags);
  if (args.command == "report") return RunReport(flags);
  if (args.command == "list") {
    for (const auto& fam : dog::sim::ScenarioFamilies()) {
      std::printf("%-16s %s\n", fam.name.c_str(), fam.description.c_str());
    }
    return 0;
  }
  if (args.command == "help" || args.command == "--help") {
    std::printf("%s", kUsage);
    return 0;
  }
  return Fail(absl::StrCat("unknown command '", args.command, "'"));
}
