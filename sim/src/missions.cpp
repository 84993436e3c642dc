#include "missions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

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

void validate_mission_options(const Heightmap& h, const MissionOptions& o) {
  if (o.count < 1 || o.count > 10000) throw InputError("count", "must be in [1, 10000]");
  if (!(o.distance > 0)) throw InputError("distance", "must be > 0");
  if (!(o.margin >= 0)) throw InputError("margin", "must be >= 0");
  if (!(o.min_separation >= 0) || !std::isfinite(o.min_separation)) throw InputError("min_separation", "must be a finite number >= 0 (m)");
  const double room = std::hypot(h.width(), h.depth()) - 2 * o.margin;
  if (o.distance > room) throw InputError("distance", "does not fit inside the map with its margin");
}

MissionDraw random_missions(const Heightmap& h, const MissionOptions& o, const std::function<bool(Mission&)>& accept) {
  validate_mission_options(h, o);
  const auto cls = classify(h, o.classes);
  Rng rng(o.seed);
  MissionDraw d;
  std::vector<Mission>& out = d.missions;
  const double lo_x = h.x0 + o.margin, hi_x = h.x0 + h.width() - o.margin;
  const double lo_y = h.y0 + o.margin, hi_y = h.y0 + h.depth() - o.margin;
  // Starts are drawn from the cells whose surroundings are low (uniformly, then jittered within
  // the cell and checked exactly): drawing over the whole map would mostly miss them.
  std::vector<int> starts;
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i)
      if (h.x(i) >= lo_x && h.x(i) <= hi_x && h.y(j) >= lo_y && h.y(j) <= hi_y &&
          area_is(h, cls, h.x(i), h.y(j), o.clear_radius, TerrainClass::Low))
        starts.push_back(j * h.nx + i);
  if (starts.empty())
    throw InputError("missions", "no ground a start may stand on: no point " + std::to_string(o.margin) +
                                     " m inside the map has low ground all round within " + std::to_string(o.clear_radius) + " m");
  const auto near_one = [&](double x, double y, bool start) {
    for (const Mission& m : out)
      if (std::hypot((start ? m.sx : m.gx) - x, (start ? m.sy : m.gy) - y) < o.min_separation) return true;
    return false;
  };
  // Tries are bounded so that a count the terrain cannot hold ends with an error, not a hang.
  const long max_candidates = 1000000 + 2000L * o.count;
  while (static_cast<int>(out.size()) < o.count) {
    if (d.candidates >= max_candidates) {
      char msg[400];
      std::snprintf(msg, sizeof msg,
                    "found only %zu of %d missions in %ld candidates (%ld with the goal off the map, %ld on the wrong "
                    "terrain class, %ld within %.1f m of another start or goal, %ld not joined on the ground truth): "
                    "ask for fewer missions or a smaller min_separation",
                    out.size(), o.count, d.candidates, d.off_map, d.class_refused, d.too_close, o.min_separation,
                    d.refused);
      throw InputError("missions", msg);
    }
    ++d.candidates;
    Mission m;
    const int cell = starts[rng.index(starts.size())];
    m.sx = h.x(cell % h.nx) + rng.uniform(-0.5, 0.5) * h.resolution;
    m.sy = h.y(cell / h.nx) + rng.uniform(-0.5, 0.5) * h.resolution;
    const double th = rng.uniform(-M_PI, M_PI);
    m.gx = m.sx + o.distance * std::cos(th);
    m.gy = m.sy + o.distance * std::sin(th);
    if (m.gx < lo_x || m.gx > hi_x || m.gy < lo_y || m.gy > hi_y) {
      ++d.off_map;
      continue;
    }
    if (!area_is(h, cls, m.sx, m.sy, o.clear_radius, TerrainClass::Low) ||
        !area_is(h, cls, m.gx, m.gy, o.clear_radius, TerrainClass::Semi)) {
      ++d.class_refused;
      continue;
    }
    if (near_one(m.sx, m.sy, true) || near_one(m.gx, m.gy, false)) {
      ++d.too_close;
      continue;
    }
    m.index = static_cast<int>(out.size()) + 1;
    if (accept && !accept(m)) {
      ++d.refused;
      continue;
    }
    out.push_back(m);
  }
  return d;
}

double mission_coverage(const Heightmap& h, const std::vector<Mission>& missions, const ClassThresholds& classes,
                        double block) {
  if (!(block > 0)) throw InputError("block", "must be > 0");
  const auto cls = classify(h, classes);
  const int bx = std::max(1, static_cast<int>(std::ceil(h.width() / block))), by = std::max(1, static_cast<int>(std::ceil(h.depth() / block)));
  const auto index = [&](double x, double y) {
    const int i = std::clamp(static_cast<int>((x - h.x0) / block), 0, bx - 1), j = std::clamp(static_cast<int>((y - h.y0) / block), 0, by - 1);
    return j * bx + i;
  };
  std::vector<uint8_t> usable(static_cast<std::size_t>(bx) * by, 0), hit(usable.size(), 0);
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i)
      if (cls[static_cast<std::size_t>(j) * h.nx + i] == TerrainClass::Low) usable[index(h.x(i), h.y(j))] = 1;
  for (const Mission& m : missions) hit[index(m.sx, m.sy)] = hit[index(m.gx, m.gy)] = 1;
  int n = 0, covered = 0;
  for (std::size_t k = 0; k < usable.size(); ++k) {
    n += usable[k];
    covered += usable[k] && hit[k];
  }
  return n ? static_cast<double>(covered) / n : 0.0;
}

}  // namespace muons::sim
