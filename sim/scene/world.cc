#include "sim/scene/world.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dog::sim {
namespace {

constexpr double kLookAheadM = 60.0;

// IDM acceleration for speed v, desired v0, gap s (m) to a leader driving at vl.
double IdmAccel(const DriverParams& p, double v, double gap, double vl) {
  const double v0 = std::max(p.desired_speed_mps, 0.1);
  double a = p.max_accel_mps2 * (1.0 - std::pow(v / v0, 4.0));
  if (std::isfinite(gap)) {
    const double dv = v - vl;
    const double s_star =
        p.min_gap_m +
        std::max(0.0, v * p.time_headway_s +
                          v * dv / (2.0 * std::sqrt(p.max_accel_mps2 * p.comfort_decel_mps2)));
    const double g = std::max(gap, 0.1);
    a -= p.max_accel_mps2 * (s_star / g) * (s_star / g);
  }
  return a;
}

}  // namespace

void World::AddStatic(Polygon polygon, StaticKind kind, double penetration_per_m) {
  StaticObstacle o;
  o.bounds = PolygonBounds(polygon);
  o.polygon = std::move(polygon);
  o.kind = kind;
  o.penetration_per_m = penetration_per_m;
  statics.push_back(std::move(o));
}

Agent World::MakeAgent(AgentClass cls, int path, double desired_speed_mps) {
  Agent a;
  a.cls = cls;
  a.path = path;
  a.driver.desired_speed_mps = desired_speed_mps;
  switch (cls) {
    case AgentClass::kCar:
      a.length_m = rng_.Uniform(4.0, 5.0);
      a.width_m = rng_.Uniform(1.7, 1.95);
      a.driver.max_accel_mps2 = rng_.Uniform(1.2, 2.2);
      break;
    case AgentClass::kTruck:
      a.length_m = rng_.Uniform(7.0, 12.0);
      a.width_m = rng_.Uniform(2.3, 2.55);
      a.driver.max_accel_mps2 = rng_.Uniform(0.7, 1.1);
      a.driver.time_headway_s = 1.6;
      break;
    case AgentClass::kCyclist:
      a.length_m = 1.8;
      a.width_m = 0.6;
      a.driver.max_accel_mps2 = 1.0;
      a.driver.comfort_decel_mps2 = 1.5;
      a.driver.time_headway_s = 1.0;
      a.driver.min_gap_m = 1.5;
      break;
    case AgentClass::kPedestrian:
      a.length_m = rng_.Uniform(0.45, 0.6);
      a.width_m = rng_.Uniform(0.5, 0.65);
      a.driver.max_accel_mps2 = 0.8;
      a.driver.comfort_decel_mps2 = 1.5;
      a.driver.time_headway_s = 0.6;
      a.driver.min_gap_m = 0.6;
      break;
  }
  return a;
}

void World::Place(Agent& a) const {
  if (a.path < 0) {
    a.velocity = Vec2::Zero();
    return;
  }
  const Path& p = paths[a.path];
  a.pose.position = p.PositionAt(a.s);
  a.pose.yaw_rad = p.HeadingAt(a.s);
  a.velocity = a.speed_mps * Vec2(std::cos(a.pose.yaw_rad), std::sin(a.pose.yaw_rad));
}

uint32_t World::AddAgent(Agent agent) {
  agent.id = next_id_++;
  if (agent.path >= 0) {
    const Path& p = paths[agent.path];
    while (agent.next_stop < static_cast<int>(p.stops.size()) &&
           p.stops[agent.next_stop].s < agent.s) {
      ++agent.next_stop;
    }
  }
  Place(agent);
  agents.push_back(std::move(agent));
  return agents.back().id;
}

double World::LeaderGap(const Agent& a, const std::vector<const Agent*>& all,
                        double* leader_speed) const {
  // Nearest agent whose centre lies in a corridor ahead of `a` and moves roughly the same way
  // (or stands still): bumper-to-bumper gap.
  const Vec2 f(std::cos(a.pose.yaw_rad), std::sin(a.pose.yaw_rad));
  const Vec2 l(-f.y(), f.x());
  const double corridor = a.cls == AgentClass::kPedestrian ? 0.6 : 0.5 * a.width_m + 0.6;
  double best = std::numeric_limits<double>::infinity();
  *leader_speed = 0.0;
  for (const Agent* o : all) {
    if (o == &a) continue;
    if ((a.cls == AgentClass::kPedestrian) != (o->cls == AgentClass::kPedestrian)) continue;
    const Vec2 d = o->pose.position - a.pose.position;
    const double ahead = d.dot(f);
    if (ahead <= 0.0 || ahead > kLookAheadM) continue;
    if (std::abs(d.dot(l)) > corridor + 0.5 * o->width_m) continue;
    const double dh = std::abs(WrapAngle(o->pose.yaw_rad - a.pose.yaw_rad));
    const bool standing = o->speed_mps < 0.3;
    if (!standing && dh > 0.8) continue;  // crossing or oncoming: not a leader
    if (standing && o->path < 0 && dh > 0.8) continue;
    const double gap = ahead - 0.5 * (a.length_m + o->length_m);
    if (gap < best) {
      best = gap;
      *leader_speed = std::max(0.0, o->velocity.dot(f));
    }
  }
  return best;
}

void World::Advance(Agent& a, double dt, const std::vector<const Agent*>& all) {
  if (a.path < 0 || a.done) return;
  if (time_s_ < a.depart_time_s) {
    a.speed_mps = 0.0;
    Place(a);
    return;
  }
  const Path& p = paths[a.path];
  double vl = 0.0;
  double gap = LeaderGap(a, all, &vl);
  // Stops: a red light (or an unfinished unsignalised wait) acts as a standing leader.
  while (a.next_stop < static_cast<int>(p.stops.size())) {
    const Path::Stop& st = p.stops[a.next_stop];
    const double d = st.s - a.s - 0.5 * a.length_m;
    if (d < -0.5 * a.length_m) {
      ++a.next_stop;
      a.waited_s = 0.0;
      continue;
    }
    bool must_stop;
    if (st.light >= 0) {
      must_stop = !lights[st.light].IsGreen(time_s_);
      // Too close to stop comfortably when the light turns: drive on.
      if (must_stop && d < a.speed_mps * a.speed_mps / (2.0 * 4.0) && a.speed_mps > 1.0) {
        must_stop = false;
      }
    } else {
      if (d < 1.0 && a.speed_mps < 0.2) a.waited_s += dt;
      must_stop = a.waited_s < st.wait_s;
    }
    if (must_stop) {
      if (d < gap) {
        gap = std::max(d, 0.0);
        vl = 0.0;
      }
    } else if (st.light < 0 && a.waited_s >= st.wait_s) {
      // Waited long enough: this stop no longer binds.
    }
    break;
  }
  const double acc =
      std::clamp(IdmAccel(a.driver, a.speed_mps, gap, vl), -8.0, a.driver.max_accel_mps2);
  const double v_new = std::max(0.0, a.speed_mps + acc * dt);
  a.s += 0.5 * (a.speed_mps + v_new) * dt;
  a.speed_mps = v_new;
  if (a.s >= p.length()) {
    a.s = p.length();
    a.done = true;
  }
  Place(a);
}

void World::Spawn() {
  for (Spawner& sp : spawners) {
    if (time_s_ < sp.next_time_s) continue;
    sp.next_time_s = time_s_ + rng_.Exponential(sp.rate_per_s);
    // Only when the path start is clear.
    const Vec2 start = paths[sp.path].PositionAt(0.0);
    bool clear = (ego.pose.position - start).norm() > 12.0;
    for (const Agent& o : agents) {
      if ((o.pose.position - start).norm() < 12.0) {
        clear = false;
        break;
      }
    }
    if (!clear) continue;
    AgentClass cls = sp.cls;
    if (cls == AgentClass::kCar && rng_.Bernoulli(sp.truck_fraction)) cls = AgentClass::kTruck;
    Agent a = MakeAgent(cls, sp.path, rng_.Uniform(sp.speed_min_mps, sp.speed_max_mps));
    a.speed_mps = a.driver.desired_speed_mps * 0.8;
    AddAgent(std::move(a));
  }
}

void World::PrefillSpawners() {
  for (const Spawner& sp : spawners) {
    const Path& p = paths[sp.path];
    const double v_mean = 0.5 * (sp.speed_min_mps + sp.speed_max_mps);
    const double spacing = std::max(v_mean / std::max(sp.rate_per_s, 1e-6), 8.0);
    for (double s = rng_.Exponential(1.0 / spacing); s < p.length() - 1.0;
         s += std::max(rng_.Exponential(1.0 / spacing), 8.0)) {
      AgentClass cls = sp.cls;
      if (cls == AgentClass::kCar && rng_.Bernoulli(sp.truck_fraction)) cls = AgentClass::kTruck;
      Agent a = MakeAgent(cls, sp.path, rng_.Uniform(sp.speed_min_mps, sp.speed_max_mps));
      if (cls == AgentClass::kPedestrian) a.driver.min_gap_m = 0.6;
      a.s = s;
      a.speed_mps = a.driver.desired_speed_mps;
      AddAgent(std::move(a));
    }
  }
}

void World::ClearAroundEgo(double clearance_m) {
  agents.erase(std::remove_if(agents.begin(), agents.end(),
                              [&](const Agent& a) {
                                if (a.path < 0) return false;  // parked / standing stays
                                const double r = 0.5 * std::hypot(a.length_m, a.width_m);
                                return (a.pose.position - ego.pose.position).norm() <
                                       clearance_m + r;
                              }),
               agents.end());
}

void World::Step(double dt) {
  std::vector<const Agent*> all;
  all.reserve(agents.size() + 1);
  for (const Agent& a : agents) all.push_back(&a);
  if (ego_active_) all.push_back(&ego);
  // Accelerations are computed from the poses at the start of the step (sequential update is
  // fine at 10 Hz; order is deterministic).
  for (Agent& a : agents) Advance(a, dt, all);
  if (ego_active_) Advance(ego, dt, all);
  if (ego.done) {
    ego.done = false;  // the ego stops at the end of its path and stays there
    ego.speed_mps = 0.0;
    Place(ego);
  }
  agents.erase(std::remove_if(agents.begin(), agents.end(), [](const Agent& a) { return a.done; }),
               agents.end());
  time_s_ += dt;
  Spawn();
}

}  // namespace dog::sim
