#include "capability.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "cache_file.hpp"
#include "drive.hpp"
#include "muons/hash.hpp"

namespace muons::sim {
namespace {

constexpr double kDeg = M_PI / 180;

// A 24 x 8 m heightmap from x = -12, y = -4, heights from f.
Heightmap test_ground(double resolution, const std::function<double(double, double)>& f) {
  Heightmap h;
  h.resolution = resolution;
  h.nx = static_cast<int>(std::round(24 / resolution)) + 1;
  h.ny = static_cast<int>(std::round(8 / resolution)) + 1;
  h.x0 = -12;
  h.y0 = -4;
  h.z.resize(static_cast<std::size_t>(h.nx) * h.ny);
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i) h.at(i, j) = static_cast<float>(f(h.x(i), h.y(j)));
  return h;
}

// Drives from (x0, 0) to (x1, 0) at `speed` with pure pursuit; the result and the largest
// distance from the line y = 0.
struct Run {
  DriveResult drive;
  double worst_offset = 0;
};
Run drive_line(const Heightmap& h, const HuskyParams& hp, double x0, double x1, double speed) {
  Husky husky(h, hp);
  husky.place(x0, 0, x1 > x0 ? 0 : M_PI);
  DriveOptions o;
  o.stuck_seconds = 4;
  o.goal_tolerance = 0.5;
  o.pursuit.speed = speed;
  Run r;
  r.drive = drive_path(husky, h, {{x0, 0}, {x1, 0}}, o);
  for (const auto& p : r.drive.trajectory) r.worst_offset = std::max(r.worst_offset, std::abs(p.y()));
  return r;
}

// The largest value in [lo, hi] for which ok() holds, assuming it holds below some value
// and fails above it; lo itself is taken to pass.
double bisect(double lo, double hi, double tolerance, const std::function<bool(double)>& ok) {
  if (ok(hi)) return hi;
  while (hi - lo > tolerance) {
    const double mid = 0.5 * (lo + hi);
    (ok(mid) ? lo : hi) = mid;
  }
  return lo;
}

// The ramp of the climb and descent tests: flat, a 3 m ramp from x = 0 at `tan`, a plateau.
double ramp(double x, double tan) { return tan * std::clamp(x, 0.0, 3.0); }

}  // namespace

VehicleCapability measure_capability(const CapabilityOptions& o) {
  const double res = o.resolution;
  const HuskyParams& hp = o.husky;
  VehicleCapability c;
  // Steps across the path at x = 0. From rest: crawling at 0.2 m/s with the front tyres a
  // few centimetres short of it, so momentum does not help. At speed: 1 m/s after 3 m.
  const auto step = [&](double start_x, double speed) {
    return [=, &hp](double height) {
      const Heightmap h = test_ground(res, [=](double x, double) { return x >= 0 ? height : 0.0; });
      const Run r = drive_line(h, hp, start_x, 4, speed);
      return r.drive.outcome == DriveOutcome::Success;
    };
  };
  c.step_from_rest = bisect(0, 0.4, o.tolerance, step(-0.6, 0.2));
  c.step_at_speed = bisect(0, 0.4, o.tolerance, step(-3.6, 1.0));
  // A block 0.2 m along the path and 0.3 m across, between the tracks (0.57 m apart).
  c.belly_bump = bisect(0, 0.4, o.tolerance, [&](double height) {
    const Heightmap h = test_ground(res, [=](double x, double y) {
      return (std::abs(x) <= 0.1 && std::abs(y) <= 0.15) ? height : 0.0;
    });
    const Run r = drive_line(h, hp, -3, 4, 1.0);
    return r.drive.outcome == DriveOutcome::Success;
  });
  const double tan_max = std::tan(60 * kDeg);
  c.climb_deg = std::atan(bisect(0, tan_max, o.tolerance, [&](double t) {
                  const Heightmap h = test_ground(res, [=](double x, double) { return ramp(x, t); });
                  return drive_line(h, hp, -3, 6, 1.0).drive.outcome == DriveOutcome::Success;
                })) / kDeg;
  // On rough ground bumps come in series and with slopes. A washboard of blocks 0.3 m long
  // across the whole path, one every 0.5 m (about the wheelbase: both axles climb at once),
  // 0.8 m or 1 m, on the flat and then on the ramp: a tyre that drops between two blocks must
  // climb out of a trench. It passes when all three spacings are driven.
  const auto washboard = [&](double bump, double tan) {
    for (double period : {0.5, 0.8, 1.0}) {
      const Heightmap h = test_ground(res, [=](double x, double) {
        const bool on_bump = x > 0.2 && x < 2.8 && std::fmod(x, period) < 0.3;
        return ramp(x, tan) + (on_bump ? bump : 0.0);
      });
      if (drive_line(h, hp, -3, 6, 1.0).drive.outcome != DriveOutcome::Success) return false;
    }
    return true;
  };
  c.washboard = bisect(0, 0.4, o.tolerance, [&](double bump) { return washboard(bump, 0); });
  const double bumps = 0.8 * c.washboard;  // a washboard it drives on the flat with margin
  c.rough_climb_deg = std::atan(bisect(0, tan_max, o.tolerance, [&](double t) { return washboard(bumps, t); })) / kDeg;
  c.descent_deg = std::atan(bisect(0, tan_max, o.tolerance, [&](double t) {
                    const Heightmap h = test_ground(res, [=](double x, double) { return ramp(x, t); });
                    return drive_line(h, hp, 6, -3, 1.0).drive.outcome == DriveOutcome::Success;
                  })) / kDeg;
  c.side_slope_deg = std::atan(bisect(0, tan_max, o.tolerance, [&](double t) {
                       const Heightmap h = test_ground(res, [=](double, double y) { return t * y; });
                       const Run r = drive_line(h, hp, -8, 8, 1.0);
                       return r.drive.outcome == DriveOutcome::Success && r.worst_offset <= 0.5;
                     })) / kDeg;
  return c;
}

VehicleCapability cached_capability(const std::string& cache_dir) {
  const CapabilityOptions o;
  const HuskyParams& p = o.husky;
  std::ostringstream key;
  key.precision(17);
  key << "v2 " << o.resolution << " " << o.tolerance << " " << p.time_step << " " << p.wheel_torque_limit << " "
      << p.friction << " " << p.max_speed << " " << p.max_omega << " " << p.max_accel << " " << p.max_alpha << " "
      << p.separation_multiplier;
  char name[64];
  std::snprintf(name, sizeof name, "/husky-capability-%016llx.txt", static_cast<unsigned long long>(fnv1a64(key.str())));
  const std::string path = cache_dir + name;
  VehicleCapability c;
  if (std::ifstream in(path); in >> c.step_from_rest >> c.step_at_speed >> c.belly_bump >> c.washboard >> c.climb_deg >>
                              c.rough_climb_deg >> c.descent_deg >> c.side_slope_deg)
    return c;
  c = measure_capability(o);
  std::filesystem::create_directories(cache_dir);
  std::ostringstream out;
  out.precision(17);
  out << c.step_from_rest << " " << c.step_at_speed << " " << c.belly_bump << " " << c.washboard << " " << c.climb_deg
      << " " << c.rough_climb_deg << " " << c.descent_deg << " " << c.side_slope_deg << "\n";
  write_cache_file(path, out.str());
  return c;
}

VehicleModel measured_vehicle(const VehicleCapability& c, double margin, bool rough_climb) {
  VehicleModel v;  // the Husky's footprint and the paper's band and coverage rules
  // TA's roughness is the largest step in a 0.25 m neighbourhood: the smaller of what the
  // tyres climb from rest (the tracker may stop in front of one) and what the belly clears.
  // Not the washboard's: 0.8 x 0.103 m leaves T2 without a start smooth enough for a
  // mission; the washboard and rough-climb figures explain failures instead (SIMULATION.md).
  v.roughness_limit = margin * std::min(c.step_from_rest, c.belly_bump);
  // Angles were measured on pure slopes of perfect grip; on rough ground roll and pitch come
  // together with bumps, so no angle limit is looser than the paper's.
  const VehicleModel paper;
  v.pitch_min = std::max(paper.pitch_min, -margin * c.climb_deg * kDeg);
  v.pitch_max = std::min(paper.pitch_max, margin * c.descent_deg * kDeg);
  v.roll_limit = std::min(paper.roll_limit, margin * c.side_slope_deg * kDeg);
  v.ground_clearance = margin * c.belly_bump;  // the block between the tracks the belly clears
  if (rough_climb && c.climb_deg > c.rough_climb_deg && c.washboard > 0) {
    // The washboard ramp's bumps were 0.8 x the washboard figure high (measure_capability).
    v.rough_climb_base = margin * c.climb_deg * kDeg;
    v.rough_climb_loss = margin * (c.climb_deg - c.rough_climb_deg) * kDeg / (0.8 * c.washboard);
  }
  v.validate();
  return v;
}

std::string capability_table(const VehicleCapability& c, const VehicleModel& paper, const VehicleModel& measured) {
  std::ostringstream o;
  char line[256];
  o << "| figure | simulated Husky | paper profile limit | measured profile limit |\n|---|---:|---:|---:|\n";
  const auto row = [&](const char* name, double value, const char* unit, double p, double m) {
    std::snprintf(line, sizeof line, "| %s | %.3f %s | %.3f %s | %.3f %s |\n", name, value, unit, p, unit, m, unit);
    o << line;
  };
  row("largest step, from rest", c.step_from_rest, "m", paper.roughness_limit, measured.roughness_limit);
  row("largest step, at 1 m/s", c.step_at_speed, "m", paper.roughness_limit, measured.roughness_limit);
  // The bump is what the paper's roughness limit stands for; the measured profile checks it as clearance.
  row("largest bump between the tracks", c.belly_bump, "m", paper.roughness_limit, measured.ground_clearance);
  row("largest washboard bumps (0.3 m long, every 0.5-1 m)", c.washboard, "m", paper.roughness_limit,
      measured.roughness_limit);
  row("steepest climb", c.climb_deg, "deg", -paper.pitch_min / kDeg, -measured.pitch_min / kDeg);
  row("steepest climb over washboard bumps 0.8 x as high", c.rough_climb_deg, "deg", -paper.pitch_min / kDeg,
      -measured.pitch_min / kDeg);
  row("steepest descent", c.descent_deg, "deg", paper.pitch_max / kDeg, measured.pitch_max / kDeg);
  row("steepest side slope", c.side_slope_deg, "deg", paper.roll_limit / kDeg, measured.roll_limit / kDeg);
  return o.str();
}

}  // namespace muons::sim
