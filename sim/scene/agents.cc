// Paths, traffic lights and agent classes (see world.h).
#include <algorithm>
#include <cmath>

#include "sim/scene/world.h"

namespace dog::sim {

const char* AgentClassName(AgentClass c) {
  switch (c) {
    case AgentClass::kCar:
      return "car";
    case AgentClass::kTruck:
      return "truck";
    case AgentClass::kCyclist:
      return "cyclist";
    case AgentClass::kPedestrian:
      return "pedestrian";
  }
  return "unknown";
}

bool TrafficLight::IsGreen(double t) const {
  double phase = std::fmod(t - green_start_s, cycle_s);
  if (phase < 0.0) phase += cycle_s;
  return phase < green_s;
}

Path::Path(std::vector<Vec2> points) : points_(std::move(points)) {
  s_.reserve(points_.size());
  double acc = 0.0;
  for (size_t i = 0; i < points_.size(); ++i) {
    if (i > 0) acc += (points_[i] - points_[i - 1]).norm();
    s_.push_back(acc);
  }
}

size_t Path::SegmentAt(double s) const {
  // Index i of the segment [i, i+1] containing s (clamped).
  if (points_.size() < 2) return 0;
  const auto it = std::upper_bound(s_.begin(), s_.end(), s);
  size_t i = it == s_.begin() ? 0 : static_cast<size_t>(it - s_.begin()) - 1;
  return std::min(i, points_.size() - 2);
}

Vec2 Path::PositionAt(double s) const {
  if (points_.empty()) return Vec2::Zero();
  if (points_.size() == 1) return points_[0];
  const size_t i = SegmentAt(s);
  const double len = s_[i + 1] - s_[i];
  const double f = len > 0.0 ? std::clamp((s - s_[i]) / len, 0.0, 1.0) : 0.0;
  return points_[i] + f * (points_[i + 1] - points_[i]);
}

double Path::HeadingAt(double s) const {
  if (points_.size() < 2) return 0.0;
  // Blend the headings of neighbouring segments near vertices so turns are smooth.
  const size_t i = SegmentAt(s);
  const Vec2 d = points_[i + 1] - points_[i];
  const double h = std::atan2(d.y(), d.x());
  const double len = s_[i + 1] - s_[i];
  const double f = len > 0.0 ? std::clamp((s - s_[i]) / len, 0.0, 1.0) : 0.0;
  if (f > 0.5 && i + 2 < points_.size()) {
    const Vec2 d2 = points_[i + 2] - points_[i + 1];
    const double h2 = std::atan2(d2.y(), d2.x());
    return WrapAngle(h + (f - 0.5) * WrapAngle(h2 - h));
  }
  if (f < 0.5 && i > 0) {
    const Vec2 d0 = points_[i] - points_[i - 1];
    const double h0 = std::atan2(d0.y(), d0.x());
    return WrapAngle(h + (f - 0.5) * WrapAngle(h - h0));
  }
  return h;
}

}  // namespace dog::sim
