// Quality of simulated data as the thesis measures it (§5.1, §5.4): on the cells the DOG marks
// occupied (BetP(O) >= 0.7), the share of dynamic cells and the Nuss baseline's accuracy,
// precision and recall — at the default Mahalanobis threshold 3 and at the threshold that
// maximises F1 — plus where its errors come from.
#ifndef DOG_SIM_DOGSIM_REPORT_H_
#define DOG_SIM_DOGSIM_REPORT_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "sim/simulator.h"

namespace dog::sim {

struct Confusion {
  double tp = 0, fp = 0, tn = 0, fn = 0;
  double accuracy() const { return (tp + tn) / std::max(1.0, tp + fp + tn + fn); }
  double precision() const { return tp / std::max(1.0, tp + fp); }
  double recall() const { return tp / std::max(1.0, tp + fn); }
  double f1() const {
    const double p = precision(), r = recall();
    return p + r > 0 ? 2 * p * r / (p + r) : 0.0;
  }
};

struct QualityReport {
  std::string scenario;
  uint64_t seed = 0;
  int frames = 0;
  double occupied_cells_per_frame = 0;
  double dynamic_fraction = 0;  // dynamic / occupied
  Confusion at_default;         // Mahalanobis >= 3
  double best_threshold = 0;    // maximises F1
  Confusion at_best;
  // Where the baseline's false positives (at threshold 3) lie, fractions of all its FPs:
  double fp_vegetation = 0;  // inside (0.3 m around) vegetation / hedges
  double fp_structure = 0;   // around buildings, walls, poles
  double fp_parked = 0;      // around parked cars / standing pedestrians
  double fp_other = 0;       // elsewhere: smear behind movers, ghosts, occlusion edges
  // Its false negatives (at 3), fractions of all FNs:
  double fn_slow = 0;  // object slower than 2 m/s
  double fn_vru = 0;   // pedestrians and cyclists
  double frames_per_s = 0;
};

// Runs `frames` frames of `config` and evaluates every frame. When `panel_path` is non-empty,
// writes a DOG | baseline | truth panel of frame `panel_frame` there.
absl::StatusOr<QualityReport> EvaluateScenario(const SimulatorConfig& config, int frames,
                                               const std::string& panel_path, int panel_frame);

}  // namespace dog::sim

#endif  // DOG_SIM_DOGSIM_REPORT_H_
