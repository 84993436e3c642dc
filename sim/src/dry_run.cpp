#include "dry_run.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "muons/error.hpp"

namespace muons::sim {

HoleFill parse_hole_fill(const std::string& name, const std::string& field) {
  if (name == "mean") return HoleFill::Mean;
  if (name == "lowest") return HoleFill::Lowest;
  throw InputError(field, "must be mean or lowest (how the dry runs' heightmap fills lidar shadows), got '" + name + "'");
}

Heightmap map_heightmap(const TerrainMap& map, const Heightmap& grid, HoleFill fill) {
  Heightmap h = grid;
  std::fill(h.z.begin(), h.z.end(), 0.0f);  // only the map's heights count
  std::vector<double> sum(h.z.size(), 0.0);
  std::vector<int> count(h.z.size(), 0);
  const Eigen::Vector3d& o = map.origin();
  map.for_each_point([&](uint32_t k) {
    const Point& p = map.points()[k];
    const long i = std::lround((p.x() + o.x() - h.x0) / h.resolution), j = std::lround((p.y() + o.y() - h.y0) / h.resolution);
    if (i < 0 || j < 0 || i >= h.nx || j >= h.ny) return;
    sum[j * h.nx + i] += p.z() + o.z();
    ++count[j * h.nx + i];
  });
  std::vector<char> known(h.z.size(), 0);
  bool any_known = false;
  for (std::size_t k = 0; k < h.z.size(); ++k)
    if (count[k]) {
      h.z[k] = static_cast<float>(sum[k] / count[k]);
      known[k] = 1;
      any_known = true;
    }
  if (!any_known) throw InputError("map", "has no points over the terrain's grid: nothing to dry-run on");
  // Holes (shadows behind crests) grow inward from their known rim, one ring per pass.
  for (bool unknown_left = true; unknown_left;) {
    unknown_left = false;
    std::vector<char> next = known;
    for (int j = 0; j < h.ny; ++j)
      for (int i = 0; i < h.nx; ++i) {
        if (known[j * h.nx + i]) continue;
        double s = 0, lowest = INFINITY;
        int n = 0;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            const int a = i + di, b = j + dj;
            if (a < 0 || b < 0 || a >= h.nx || b >= h.ny || !known[b * h.nx + a]) continue;
            s += h.at(a, b);
            lowest = std::min(lowest, double(h.at(a, b)));
            ++n;
          }
        if (n) {
          h.at(i, j) = static_cast<float>(fill == HoleFill::Lowest ? lowest : s / n);
          next[j * h.nx + i] = 1;
        } else {
          unknown_left = true;
        }
      }
    known.swap(next);
  }
  return h;
}

Heightmap sharpened(const Heightmap& map, double amount) {
  const auto blur = [](const Heightmap& h, int di, int dj) {
    Heightmap b = h;
    for (int j = 0; j < h.ny; ++j)
      for (int i = 0; i < h.nx; ++i) {
        const int i0 = std::max(0, i - di), j0 = std::max(0, j - dj);
        const int i1 = std::min(h.nx - 1, i + di), j1 = std::min(h.ny - 1, j + dj);
        b.at(i, j) = 0.25f * h.at(i0, j0) + 0.5f * h.at(i, j) + 0.25f * h.at(i1, j1);
      }
    return b;
  };
  const Heightmap b = blur(blur(map, 1, 0), 0, 1);
  Heightmap out = map;
  for (std::size_t k = 0; k < out.z.size(); ++k)
    out.z[k] = static_cast<float>(map.z[k] + amount * (double(map.z[k]) - b.z[k]));
  return out;
}

DryRunGrounds::DryRunGrounds(const Heightmap& mean_filled, const TerrainMap& map, HoleFill fill, double sharpen) {
  grounds_.push_back(fill == HoleFill::Mean ? &mean_filled : &filled_.emplace(map_heightmap(map, mean_filled, fill)));
  if (sharpen > 0) grounds_.push_back(&sharp_.emplace(sharpened(*grounds_.front(), sharpen)));
}

std::vector<HuskyParams> dry_run_vehicles(const HuskyParams& nominal, double weak_friction) {
  HuskyParams weak = nominal;
  weak.friction = weak_friction;
  return {nominal, weak};
}

void place_at_start(Husky& husky, const std::vector<Eigen::Vector2d>& path, const PursuitParams& pursuit) {
  const Eigen::Vector2d d = PurePursuit(path, pursuit).point_at(pursuit.lookahead) - path[0];
  husky.place(path[0].x(), path[0].y(), std::atan2(d.y(), d.x()));
}

std::vector<Eigen::Vector2d> offset_start(std::vector<Eigen::Vector2d> path, double offset) {
  if (path.size() < 2) return path;
  const Eigen::Vector2d d = path[1] - path[0];
  const double n = d.norm();
  if (n > 1e-9) path[0] += offset * Eigen::Vector2d(-d.y(), d.x()) / n;
  return path;
}

DriveResult drive_plan(const Heightmap& ground, const HuskyParams& vehicle, const std::vector<Eigen::Vector2d>& path,
                       const DriveOptions& options, const DriveHook& hook) {
  Husky husky(ground, vehicle);
  // A skid-steer vehicle cannot always turn on the spot on rough ground, and a plan's first
  // few centimetres say little about where it goes: start facing where the tracker steers.
  place_at_start(husky, path, options.pursuit);
  return drive_path(husky, ground, path, options, hook);
}

namespace {

// The drives of one ground in dry_run's order, up to the first failure (stop_at_failure) or
// all of them; how many passed. `failed_at` gets where the first failing drive ended, once.
int drive_each(const Heightmap& ground, const std::vector<Eigen::Vector2d>& path,
               const std::vector<HuskyParams>& vehicles, const DriveOptions& options,
               const std::vector<double>& start_offsets, double min_progress, bool stop_at_failure,
               Eigen::Vector2d* failed_at) {
  // A dry run never backs out of a stall (DriveOptions::recovery): a plan the Husky would
  // have to back out of is the plan to avoid, and recoveries are for the drive a trial judges.
  DriveOptions once = options;
  once.recovery.attempts = 0;
  bool failed = false;
  const auto drives = [&](const HuskyParams& v, const std::vector<Eigen::Vector2d>& p) {
    const DriveResult r = drive_plan(ground, v, p, once);
    const bool ok = r.outcome == DriveOutcome::Success && r.least_progress >= min_progress;
    if (!ok && !failed && failed_at) *failed_at = Eigen::Vector2d(r.final_state.x, r.final_state.y);
    failed = failed || !ok;
    return ok;
  };
  int passed = 0;
  for (const HuskyParams& v : vehicles) {
    if (drives(v, path)) ++passed;
    else if (stop_at_failure) return passed;
  }
  if (vehicles.empty()) return passed;
  for (double d : start_offsets)
    for (double side : {1.0, -1.0}) {
      if (drives(vehicles.front(), offset_start(path, side * d))) ++passed;
      else if (stop_at_failure) return passed;
    }
  return passed;
}

}  // namespace

int drives_per_ground(std::size_t vehicles, std::size_t start_offsets) {
  return static_cast<int>(vehicles + 2 * start_offsets);
}

int dry_run(const Heightmap& ground, const std::vector<Eigen::Vector2d>& path, const std::vector<HuskyParams>& vehicles,
            const DriveOptions& options, const std::vector<double>& start_offsets, double min_progress,
            Eigen::Vector2d* failed_at) {
  return drive_each(ground, path, vehicles, options, start_offsets, min_progress, true, failed_at);
}

int dry_run(const std::vector<const Heightmap*>& grounds, const std::vector<Eigen::Vector2d>& path,
            const std::vector<HuskyParams>& vehicles, const DriveOptions& options,
            const std::vector<double>& start_offsets, double min_progress, Eigen::Vector2d* failed_at) {
  const int per_ground = drives_per_ground(vehicles.size(), start_offsets.size());
  int passed = 0;
  for (const Heightmap* g : grounds) {
    const int here = dry_run(*g, path, vehicles, options, start_offsets, min_progress, failed_at);
    passed += here;
    if (here < per_ground) break;
  }
  return passed;
}

int dry_run_every_drive(const std::vector<const Heightmap*>& grounds, const std::vector<Eigen::Vector2d>& path,
                        const std::vector<HuskyParams>& vehicles, const DriveOptions& options,
                        const std::vector<double>& start_offsets, double min_progress, Eigen::Vector2d* failed_at) {
  const int per_ground = drives_per_ground(vehicles.size(), start_offsets.size());
  int passed = 0;
  std::optional<Eigen::Vector2d> first_failure;
  for (const Heightmap* g : grounds) {
    Eigen::Vector2d stopped = Eigen::Vector2d::Zero();
    const int here = drive_each(*g, path, vehicles, options, start_offsets, min_progress, false, &stopped);
    if (here < per_ground && !first_failure) first_failure = stopped;
    passed += here;
  }
  if (first_failure && failed_at) *failed_at = *first_failure;
  return passed;
}

}  // namespace muons::sim
