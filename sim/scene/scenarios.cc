#include "sim/scene/scenarios.h"

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace dog::sim {

std::vector<ScenarioInfo> ScenarioFamilies() {
  return {
      {"arterial", "six-lane street, passing and oncoming traffic, a signalised cross street"},
      {"intersection",
       "four-lane crossing with traffic lights, protected left turns, right turns, "
       "pedestrian crossings; the ego stops and turns"},
      {"downtown",
       "two-lane street with parked cars, pedestrians on sidewalks and signalised "
       "crossings, cyclists, slow traffic"},
      {"limited_traffic",
       "narrow shared street: many pedestrians, cyclists, slow delivery cars, "
       "planters and bollards"},
      {"parking_lot",
       "shopping-centre parking lot: rows of parked cars, cars leaving slots, "
       "pedestrians walking to the entrance, lamp posts and hedges"},
  };
}

absl::StatusOr<World> MakeScenario(std::string_view name, uint64_t seed) {
  World w = [&]() -> World {
    if (name == "arterial") return MakeArterial(seed);
    if (name == "intersection") return MakeIntersection(seed);
    if (name == "downtown") return MakeDowntown(seed);
    if (name == "limited_traffic") return MakeLimitedTraffic(seed);
    if (name == "parking_lot") return MakeParkingLot(seed);
    return World(seed);
  }();
  if (w.ego.path < 0) {
    std::string known;
    for (const ScenarioInfo& f : ScenarioFamilies())
      absl::StrAppend(&known, known.empty() ? "" : ", ", f.name);
    return absl::NotFoundError(
        absl::StrCat("unknown scenario '", std::string(name), "'; expected one of: ", known));
  }
  w.set_ego_active(false);
  return w;
}

}  // namespace dog::sim
