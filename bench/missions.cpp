#include "missions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "muons/error.hpp"
#include "muons/random.hpp"

namespace muons::bench {

std::vector<Mission> random_missions(const TerrainAssessor& ta, int n, double distance, uint64_t seed) {
  if (n < 1) throw InputError("--missions", "must be at least 1, got " + std::to_string(n));
  Rng rng(seed);
  const Bounds& b = ta.map().bounds();
  const double margin = 3.0;
  std::vector<Mission> out;
  for (int tries = 0; static_cast<int>(out.size()) < n && tries < 100000; ++tries) {
    const double sx = rng.uniform(b.min.x() + margin, b.max.x() - margin);
    const double sy = rng.uniform(b.min.y() + margin, b.max.y() - margin);
    const double th = rng.uniform(-M_PI, M_PI);
    const double gx = sx + distance * std::cos(th), gy = sy + distance * std::sin(th);
    if (gx < b.min.x() + margin || gx > b.max.x() - margin || gy < b.min.y() + margin || gy > b.max.y() - margin)
      continue;
    if (!ta.assess(sx, sy, th).traversable || !ta.assess(gx, gy, th).traversable) continue;
    out.push_back({sx, sy, gx, gy});
  }
  // Fewer missions than asked would skew every figure made from them (and none divides by zero).
  if (static_cast<int>(out.size()) < n) {
    const double inner = std::hypot(b.max.x() - b.min.x() - 2 * margin, b.max.y() - b.min.y() - 2 * margin);
    char what[200];
    if (inner < distance)
      std::snprintf(what, sizeof what, "a %.0f m mission does not fit a %.0f x %.0f m map (both ends %.0f m inside it)",
                    distance, b.max.x() - b.min.x(), b.max.y() - b.min.y(), margin);
    else
      std::snprintf(what, sizeof what, "found %zu of %d missions of %.0f m whose ends pass TA in 100000 draws",
                    out.size(), n, distance);
    throw InputError(inner < distance ? "--size" : "--missions", what);
  }
  return out;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos)), hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

}  // namespace muons::bench
