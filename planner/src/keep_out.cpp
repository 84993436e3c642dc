#include "muons/keep_out.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "muons/error.hpp"

namespace muons {

void validate_keep_out(const std::vector<KeepOutZone>& zones, double sx, double sy, double gx, double gy,
                       const std::string& field) {
  for (std::size_t i = 0; i < zones.size(); ++i) {
    const KeepOutZone& z = zones[i];
    const std::string name = field + "[" + std::to_string(i) + "]";
    if (!std::isfinite(z.x) || !std::isfinite(z.y)) throw InputError(name, "x and y must be finite numbers");
    if (!std::isfinite(z.radius) || z.radius <= 0 || z.radius > kMaxKeepOutRadius)
      throw InputError(name + ".radius", "must be a finite number in (0, " + std::to_string(static_cast<int>(kMaxKeepOutRadius)) + "] (m)");
    for (const auto& [px, py, which] : {std::tuple{sx, sy, "start"}, std::tuple{gx, gy, "goal"}})
      if (std::hypot(px - z.x, py - z.y) < z.radius) {
        char msg[160];
        std::snprintf(msg, sizeof msg, "holds the %s (%.2f, %.2f): a plan could not %s it", which, px, py,
                      which == std::string("start") ? "leave" : "reach");
        throw InputError(name, msg);
      }
  }
}

bool footprint_in_zone(const KeepOutZone& zone, double x, double y, double yaw, double length, double width) {
  return footprint_in_zone(zone, x, y, std::cos(yaw), std::sin(yaw), length, width);
}

bool footprint_in_zone(const KeepOutZone& zone, double x, double y, double c, double s, double length, double width) {
  // The zone's centre in the vehicle's frame, and its distance to the rectangle.
  const double dx = zone.x - x, dy = zone.y - y;
  const double u = std::max(0.0, std::abs(c * dx + s * dy) - length / 2);
  const double v = std::max(0.0, std::abs(-s * dx + c * dy) - width / 2);
  return u * u + v * v < zone.radius * zone.radius;
}

}  // namespace muons
