// dog_sim_bench: frames per second, peak memory and the per-stage split of the DOG simulator at
// the reference size (600 x 600 cells of 0.15 m, 2e6 persistent + 2e5 newborn particles).
//   dog_sim_bench [--scenario arterial] [--frames 30] [--warmup 5] [--threads 0]
//                 [--particles 2000000] [--newborn 200000] [--rows 600] [--cols 600]
// Goal (issue: DOG simulator): >= 10 frames/s for the filter on a 2-core machine, <= 2 GiB.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "sim/simulator.h"

namespace {

double PeakRssMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;  // Linux reports KiB
}

}  // namespace

int main(int argc, char** argv) {
  dog::sim::SimulatorConfig c;
  c.scenario = "arterial";
  int frames = 30, warmup = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    int64_t n = 0;
    if (k == "--scenario") {
      c.scenario = v;
      continue;
    }
    if (!absl::SimpleAtoi(v, &n)) {
      std::fprintf(stderr, "bad value %s for %s\n", v.c_str(), k.c_str());
      return 2;
    }
    if (k == "--frames")
      frames = static_cast<int>(n);
    else if (k == "--warmup")
      warmup = static_cast<int>(n);
    else if (k == "--threads")
      c.threads = static_cast<int>(n);
    else if (k == "--particles")
      c.filter.persistent_particles = static_cast<int>(n);
    else if (k == "--newborn")
      c.filter.newborn_particles = static_cast<int>(n);
    else if (k == "--rows")
      c.rows = static_cast<int>(n);
    else if (k == "--cols")
      c.cols = static_cast<int>(n);
    else {
      std::fprintf(stderr, "unknown flag %s\n", k.c_str());
      return 2;
    }
  }
  c.filter_warmup_frames = warmup;
  auto sim = dog::sim::Simulator::Create(c);
  if (!sim.ok()) {
    std::fprintf(stderr, "%s\n", sim.status().ToString().c_str());
    return 1;
  }
  dog::sim::SimFrame f = (*sim)->NewFrame();
  // The first Next() also runs the warm-up frames; time the frames after it.
  if (absl::Status s = (*sim)->Next(&f); !s.ok()) return 1;
  std::vector<dog::sim::SimStageTimes> t;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < frames; ++k) {
    if (absl::Status s = (*sim)->Next(&f); !s.ok()) {
      std::fprintf(stderr, "%s\n", s.ToString().c_str());
      return 1;
    }
    t.push_back(f.times);
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto mean = [&](auto get) {
    double s = 0;
    for (const auto& x : t) s += get(x);
    return s / std::max<size_t>(1, t.size());
  };
  const double world = mean([](const auto& x) { return x.world_ms; });
  const double ray = mean([](const auto& x) { return x.raycast_ms; });
  const double meas = mean([](const auto& x) { return x.measurement_ms; });
  const double pred = mean([](const auto& x) { return x.filter.predict_ms; });
  const double asg = mean([](const auto& x) { return x.filter.assign_ms; });
  const double upd = mean([](const auto& x) { return x.filter.update_ms; });
  const double mom = mean([](const auto& x) { return x.filter.moments_ms; });
  const double birth = mean([](const auto& x) { return x.filter.birth_ms; });
  const double res = mean([](const auto& x) { return x.filter.resample_ms; });
  const double truth = mean([](const auto& x) { return x.truth_ms; });
  const double filt = pred + asg + upd + mom + birth + res;
  std::printf("dog_sim_bench: %s, %dx%d cells, %d + %d particles, %d threads, %d frames\n",
              c.scenario.c_str(), c.rows, c.cols, c.filter.persistent_particles,
              c.filter.newborn_particles, (*sim)->config().threads, frames);
  std::printf("  stage           ms/frame\n");
  std::printf("  world            %7.2f\n  ray casting      %7.2f\n  measurement grid %7.2f\n",
              world, ray, meas);
  std::printf("  predict          %7.2f\n  assign (sort)    %7.2f\n  update           %7.2f\n",
              pred, asg, upd);
  std::printf("  moments          %7.2f\n  birth            %7.2f\n  resample         %7.2f\n", mom,
              birth, res);
  std::printf("  ground truth     %7.2f\n", truth);
  std::printf("  filter total     %7.2f  -> %.1f frames/s (filter only)\n", filt, 1000.0 / filt);
  std::printf("  end to end       %7.2f  -> %.1f frames/s (sensor + filter + truth)\n",
              1000.0 * wall_s / frames, frames / wall_s);
  std::printf("  filter buffers   %7.1f MiB\n  peak RSS         %7.1f MiB\n",
              (*sim)->filter().memory_bytes() / 1048576.0, PeakRssMiB());
  return 0;
}
