#include "muons/synthetic_terrain.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <unordered_map>

#include "muons/error.hpp"
#include "muons/random.hpp"

namespace muons::synthetic {

PointList sample_heightfield(double x0, double y0, double x1, double y1, double spacing, const Heightfield& h,
                             uint64_t seed, double jitter) {
  if (!(spacing > 0)) throw InputError("spacing", "must be > 0");
  if (!(x1 > x0) || !(y1 > y0)) throw InputError("extent", "must be non-empty");
  Rng rng(seed);
  const long nx = static_cast<long>(std::floor((x1 - x0) / spacing)) + 1;
  const long ny = static_cast<long>(std::floor((y1 - y0) / spacing)) + 1;
  PointList pts;
  pts.reserve(static_cast<std::size_t>(nx * ny));
  for (long j = 0; j < ny; ++j) {
    for (long i = 0; i < nx; ++i) {
      const double x = std::clamp(x0 + i * spacing + jitter * spacing * rng.uniform(-1, 1), x0, x1);
      const double y = std::clamp(y0 + j * spacing + jitter * spacing * rng.uniform(-1, 1), y0, y1);
      pts.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(h(x, y)));
    }
  }
  return pts;
}

namespace {

struct Wave { double kx, ky, phase, amp; };
struct Mound { double x, y, height, sigma; };
struct Rock { double x, y, radius, height; };

struct RoughTerrain {
  std::vector<Wave> waves;
  std::vector<Mound> mounds;
  // Mounds by 12 m bucket (a mound reaches under 4 sigma < 12 m), each bucket's in their order.
  std::unordered_map<int64_t, std::vector<uint32_t>> mound_cells;
  static constexpr double kMoundCell = 12.0;
  std::unordered_map<int64_t, std::vector<Rock>> rock_cells;  // 4 m buckets
  static constexpr double kRockCell = 4.0;

  static int64_t key(long i, long j) { return (static_cast<int64_t>(i) << 32) ^ static_cast<uint32_t>(j); }

  double operator()(double x, double y) const {
    double z = 0;
    for (const Wave& w : waves) z += w.amp * std::cos(w.kx * x + w.ky * y + w.phase);
    // The mounds near enough, summed in their own order: the sum over all of them, bit for bit
    // (the others add nothing), without visiting a site's thousands.
    thread_local std::vector<uint32_t> near;
    near.clear();
    const long mi = static_cast<long>(std::floor(x / kMoundCell)), mj = static_cast<long>(std::floor(y / kMoundCell));
    for (long j = mj - 1; j <= mj + 1; ++j)
      for (long i = mi - 1; i <= mi + 1; ++i)
        if (auto it = mound_cells.find(key(i, j)); it != mound_cells.end()) near.insert(near.end(), it->second.begin(), it->second.end());
    std::sort(near.begin(), near.end());
    for (uint32_t k : near) {
      const Mound& m = mounds[k];
      const double d2 = (x - m.x) * (x - m.x) + (y - m.y) * (y - m.y);
      if (d2 < 16 * m.sigma * m.sigma) z += m.height * std::exp(-d2 / (2 * m.sigma * m.sigma));
    }
    const long ci = static_cast<long>(std::floor(x / kRockCell)), cj = static_cast<long>(std::floor(y / kRockCell));
    double rock = 0;
    for (long j = cj - 1; j <= cj + 1; ++j)
      for (long i = ci - 1; i <= ci + 1; ++i) {
        auto it = rock_cells.find(key(i, j));
        if (it == rock_cells.end()) continue;
        for (const Rock& r : it->second) {
          const double d = std::hypot(x - r.x, y - r.y);
          // Flat-topped with a 3 cm flank: a step a lidar map shows as such.
          if (d < r.radius + 0.03) rock = std::max(rock, r.height * std::min(1.0, (r.radius + 0.03 - d) / 0.03));
        }
      }
    return z + rock;
  }
};

}  // namespace

Heightfield rough_terrain_height(const RoughTerrainOptions& o) {
  if (!(o.size > 0)) throw InputError("size", "must be > 0");
  auto t = std::make_shared<RoughTerrain>();
  Rng rng(o.seed);
  // Rolling base: octaves with amplitude ~ wavelength^1.2, two random directions each.
  const double scale = o.relief / 3.0;
  const double octaves[5][2] = {{50, 1.5}, {25, 0.6}, {12, 0.25}, {6, 0.08}, {3, 0.03}};
  for (const auto& oc : octaves)
    for (int d = 0; d < 2; ++d) {
      const double theta = rng.uniform(0, 2 * M_PI), k = 2 * M_PI / oc[0];
      t->waves.push_back({k * std::cos(theta), k * std::sin(theta), rng.uniform(0, 2 * M_PI), scale * oc[1] / 2});
    }
  const double half = o.size / 2;
  const auto clear_of = [&](double x, double y, double extent) {
    for (const KeepClear& k : o.keep_clear)
      if (std::hypot(x - k.x, y - k.y) < k.radius + extent) return false;
    return true;
  };
  const int mounds = o.mounds > 0 ? o.mounds : static_cast<int>(o.size * o.size / 250);
  for (int n = 0, tries = 0; n < mounds && tries < 100 * mounds; ++tries) {
    Mound m{rng.uniform(-half, half), rng.uniform(-half, half), rng.uniform(1.5, 3.0), rng.uniform(1.5, 3.0)};
    if (!clear_of(m.x, m.y, 2.5 * m.sigma)) continue;
    t->mound_cells[RoughTerrain::key(static_cast<long>(std::floor(m.x / RoughTerrain::kMoundCell)),
                                     static_cast<long>(std::floor(m.y / RoughTerrain::kMoundCell)))]
        .push_back(static_cast<uint32_t>(t->mounds.size()));
    t->mounds.push_back(m);
    ++n;
  }
  const int rocks = o.rocks > 0 ? o.rocks : static_cast<int>(o.size * o.size / 25);
  for (int n = 0, tries = 0; n < rocks && tries < 100 * rocks; ++tries) {
    Rock r{rng.uniform(-half, half), rng.uniform(-half, half), rng.uniform(0.15, 0.5), rng.uniform(0.22, 0.45)};
    if (!clear_of(r.x, r.y, r.radius + 0.6)) continue;
    t->rock_cells[RoughTerrain::key(static_cast<long>(std::floor(r.x / RoughTerrain::kRockCell)),
                                    static_cast<long>(std::floor(r.y / RoughTerrain::kRockCell)))]
        .push_back(r);
    ++n;
  }
  return [t](double x, double y) { return (*t)(x, y); };
}

PointList rough_terrain(const RoughTerrainOptions& o) {
  const double half = o.size / 2;
  return sample_heightfield(-half, -half, half, half, o.spacing, rough_terrain_height(o), o.seed + 1);
}

}  // namespace muons::synthetic
