// Scenario families modelled on the thesis recording (Piewak 2016, §4.1.1, Figure 4.3). Each is
// a function of the seed only: layout (buildings, trees, parked cars), traffic (spawn times,
// speeds, body sizes) and the ego's manoeuvre all derive from it.
#ifndef DOG_SIM_SCENE_SCENARIOS_H_
#define DOG_SIM_SCENE_SCENARIOS_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "sim/scene/world.h"

namespace dog::sim {

struct ScenarioInfo {
  std::string name;
  std::string description;
};

// The families, in a fixed order: arterial, intersection, downtown, limited_traffic,
// parking_lot.
std::vector<ScenarioInfo> ScenarioFamilies();

// Builds the world of a family for `seed`. NOT_FOUND naming the known families for an unknown
// name. The returned world has the ego inactive; Simulator runs the warm-up and activates it.
absl::StatusOr<World> MakeScenario(std::string_view name, uint64_t seed);

// Family builders (one file each).
World MakeArterial(uint64_t seed);
World MakeIntersection(uint64_t seed);
World MakeDowntown(uint64_t seed);
World MakeLimitedTraffic(uint64_t seed);
World MakeParkingLot(uint64_t seed);

}  // namespace dog::sim

#endif  // DOG_SIM_SCENE_SCENARIOS_H_
