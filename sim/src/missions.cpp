#include "missions.hpp"

#include <cmath>

#include "muons/error.hpp"
#include "muons/random.hpp"

namespace muons::sim {

bool area_is(const Heightmap& h, const std::vector<TerrainClass>& cls, double x, double y, double radius,
             TerrainClass worst) {
  const int r = static_cast<int>(std::ceil(radius / h.resolution));
  const int ci = static_cast<int>(std::round((x - h.x0) / h.resolution));
  const int cj = static_cast<int>(std::round((y - h.y0) / h.resolution));
  for (int j = cj - r; j <= cj + r; ++j)
    for (int i = ci - r; i <= ci + r; ++i) {
      if (i < 0 || j < 0 || i >= h.nx || j >= h.ny) return false;
      if ((i - ci) * (i - ci) + (j - cj) * (j - cj) > r * r) continue;
      if (cls[static_cast<std::size_t>(j) * h.nx + i] > worst) return false;
    }
  return true;
}

std::vector<Mission> random_missions(const Heightmap& h, const MissionOptions& o,
                                     const std::function<bool(const Mission&)>& accept) {
  if (o.count < 1 || o.count > 10000) throw InputError("count", "must be in [1, 10000]");
  if (!(o.distance > 0)) throw InputError("distance", "must be > 0");
  if (!(o.margin >= 0)) throw InputError("margin", "must be >= 0");
  const double room = std::hypot(h.width(), h.depth()) - 2 * o.margin;
  if (o.distance > room) throw InputError("distance", "does not fit inside the map with its margin");
  const auto cls = classify(h, o.classes);
  Rng rng(o.seed);
  std::vector<Mission> out;
  const double lo_x = h.x0 + o.margin, hi_x = h.x0 + h.width() - o.margin;
  const double lo_y = h.y0 + o.margin, hi_y = h.y0 + h.depth() - o.margin;
  for (long tries = 0; static_cast<int>(out.size()) < o.count; ++tries) {
    if (tries > 20000000)
      throw InputError("map", "found only " + std::to_string(out.size()) + " of " + std::to_string(o.count) +
                                  " missions: too little low-roughness terrain for starts");
    Mission m;
    m.sx = rng.uniform(lo_x, hi_x);
    m.sy = rng.uniform(lo_y, hi_y);
    const double th = rng.uniform(-M_PI, M_PI);
    m.gx = m.sx + o.distance * std::cos(th);
    m.gy = m.sy + o.distance * std::sin(th);
    if (m.gx < lo_x || m.gx > hi_x || m.gy < lo_y || m.gy > hi_y) continue;
    if (!area_is(h, cls, m.sx, m.sy, o.clear_radius, TerrainClass::Low)) continue;
    if (!area_is(h, cls, m.gx, m.gy, o.clear_radius, TerrainClass::Semi)) continue;
    m.index = static_cast<int>(out.size()) + 1;
    if (accept && !accept(m)) continue;
    out.push_back(m);
  }
  return out;
}

}  // namespace muons::sim
