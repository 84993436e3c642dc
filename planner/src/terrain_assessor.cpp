#include "muons/terrain_assessor.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "muons/error.hpp"

namespace muons {

const char* ta_reason_name(TaReason reason) {
  switch (reason) {
    case TaReason::Traversable: return "traversable";
    case TaReason::OffMap: return "off_map";
    case TaReason::Hole: return "hole";
    case TaReason::Obstacle: return "obstacle";
    case TaReason::Roll: return "roll";
    case TaReason::Pitch: return "pitch";
    case TaReason::Rough: return "rough";
    case TaReason::LevelChange: return "level_change";
    case TaReason::Clearance: return "clearance";
    case TaReason::Sparse: return "sparse";
  }
  return "unknown";
}

TerrainAssessor::TerrainAssessor(std::shared_ptr<const TerrainMap> map, VehicleModel vehicle)
    : map_(std::move(map)), vehicle_(vehicle) {
  if (!map_) throw InputError("map", "no map");
  vehicle_.validate();
  // TA needs 2.5 spacings across the vehicle (every line across it holds two points or
  // more). Where the map is sparser a footprint is not assessed (Sparse); a map too sparse on
  // 95 % of its area or more is refused, saying how sparse and where.
  const double across = std::min(vehicle_.length, vehicle_.width);
  max_spacing_ = across / 2.5;
  const double sparse = map_->sparse_fraction(static_cast<float>(max_spacing_));
  if (sparse >= 0.95) {
    const double s = map_->stats().spacing;
    char msg[400];
    std::snprintf(msg, sizeof msg,
                  "point spacing (median %.3f m) is too sparse for the %.2f x %.2f m footprint on %.0f %% of the map: "
                  "terrain assessment needs 2.5 point spacings across the vehicle (local spacing <= %.3f m), this map "
                  "gives ~%.1f points per footprint",
                  s, vehicle_.length, vehicle_.width, 100.0 * sparse, max_spacing_,
                  vehicle_.length * vehicle_.width / (s * s));
    throw InputError("map", msg);
  }
  slope_tan_ = std::tan(std::min(1.2, std::max({-vehicle_.pitch_min, vehicle_.pitch_max, vehicle_.roll_limit})));
}

double TerrainAssessor::cast_height(double z, double distance) const {
  return z + distance * slope_tan_ + vehicle_.patch_band;
}
std::optional<double> TerrainAssessor::surface_near(double x, double y, double z) const {
  const auto hit = map_->caster().surface_below(x, y, z + vehicle_.patch_band, 2 * vehicle_.patch_band);
  if (!hit) return std::nullopt;
  return *hit;
}

double TerrainAssessor::max_drop(double distance) const {
  return distance * slope_tan_ + 2.0 * vehicle_.patch_band;
}

Assessment TerrainAssessor::assess(double x, double y, double yaw, std::optional<double> z_from) const {
  std::optional<double> z;
  if (z_from) {
    auto hit = map_->caster().surface_below(x, y, *z_from, *z_from - map_->bounds().min.z() + 1.0);
    if (hit) z = *hit;
  } else {
    z = map_->surface_z(x, y);
  }
  if (!z) {
    ++evaluations_;
    Assessment a;
    a.reason = map_->bounds().contains_xy(x, y) ? TaReason::Hole : TaReason::OffMap;
    a.pose.x = x;
    a.pose.y = y;
    a.pose.yaw = yaw;
    return a;
  }
  return assess_at(x, y, *z, yaw);
}

Assessment TerrainAssessor::assess_at(double x, double y, double zs, double yaw) const {
  Assessment a = assess_footprint(x, y, zs, yaw);
  if (!a.traversable || a.forgiven || vehicle_.drift_margin <= 0) return a;
  // The vehicle drifted to either side: on the surface there (the level of this pose), it must pass too.
  const double d = vehicle_.drift_margin, lx = -std::sin(yaw) * d, ly = std::cos(yaw) * d;
  for (const double side : {1.0, -1.0}) {
    const double xs = x + side * lx, ys = y + side * ly;
    const auto z = surface_near(xs, ys, zs);
    Assessment b;
    if (z) {
      b = assess_footprint(xs, ys, *z, yaw);
    } else {
      ++evaluations_;
      b.reason = map_->bounds().contains_xy(xs, ys) ? TaReason::Hole : TaReason::OffMap;
    }
    if (b.traversable) continue;
    a.traversable = false;
    a.reason = b.reason;
    a.beside = true;
    forgive(a);
    return a;
  }
  return a;
}

Assessment TerrainAssessor::assess_footprint(double x, double y, double zs, double yaw) const {
  ++evaluations_;
  Assessment a;
  a.pose.x = x;
  a.pose.y = y;
  a.pose.z = zs;
  a.pose.yaw = yaw;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double hl = vehicle_.length / 2, hw = vehicle_.width / 2;
  const double cw = hw + vehicle_.tracking_margin;  // half the corridor's width
  const double ex = std::abs(c) * hl + std::abs(s) * cw, ey = std::abs(s) * hl + std::abs(c) * cw;
  const double band_top = zs + vehicle_.patch_band;
  const PointList& pts = map_->points();
  const std::vector<float>& rough = map_->roughness();
  // The patch's demands follow the map's local spacing s: coverage cells of about two
  // spacings (an empty one is a hole or the map edge) and a share of the points the area holds.
  const double sp = map_->spacing_at(x, y);
  if (sp > max_spacing_) {
    a.reason = TaReason::Sparse;
    forgive(a);
    return a;
  }
  const double cover_cell = std::max(2.0 * sp, 0.15);
  const int cover_nx = std::clamp(static_cast<int>(vehicle_.length / cover_cell), 1, 8);
  const int cover_ny = std::clamp(static_cast<int>(vehicle_.width / cover_cell), 1, 8);
  // A share (min_fill) of the points the footprint holds at this spacing, and at least
  // min_patch_points (on a DTM's coarse posts under a rover, set it to what a footprint holds).
  const int min_points = std::max(vehicle_.min_patch_points,
                                  static_cast<int>(vehicle_.min_fill * vehicle_.length * vehicle_.width / (sp * sp)));

  // Patch points in the vehicle frame (u ahead, v left, d from the surface point), kept only
  // for the clearance check.
  thread_local std::vector<std::array<double, 5>> patch;
  const bool clearance = vehicle_.ground_clearance > 0;
  patch.clear();
  uint64_t covered = 0;  // bit per coverage cell (at most 8 x 8)
  int n = 0, above = 0;
  double max_rough = 0, max_rough_beside = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
  map_->grid().for_each_in_box(
      static_cast<float>(x - ex), static_cast<float>(y - ey), static_cast<float>(x + ex), static_cast<float>(y + ey),
      static_cast<float>(zs - vehicle_.patch_band), static_cast<float>(band_top + vehicle_.body_height),
      [&](uint32_t k) {
        const Point& p = pts[k];
        const double dx = p.x() - x, dy = p.y() - y;
        const double u = c * dx + s * dy, v = -s * dx + c * dy;
        if (std::abs(u) > hl || std::abs(v) > cw) return;
        if (p.z() > band_top) {
          ++above;
          return;
        }
        if (std::abs(v) > hw) {  // beside the footprint, in the tracking corridor: its steps only
          max_rough_beside = std::max(max_rough_beside, static_cast<double>(rough[k]));
          return;
        }
        const Eigen::Vector3d d(dx, dy, p.z() - zs);
        ++n;
        sum += d;
        sq.noalias() += d * d.transpose();
        max_rough = std::max(max_rough, static_cast<double>(rough[k]));
        if (clearance) patch.push_back({u, v, d.x(), d.y(), d.z()});
        const int ci = std::min(cover_nx - 1, static_cast<int>((u + hl) / vehicle_.length * cover_nx));
        const int cj = std::min(cover_ny - 1, static_cast<int>((v + hw) / vehicle_.width * cover_ny));
        covered |= uint64_t{1} << (cj * cover_nx + ci);
      });
  a.points = n;
  a.roughness = std::max(max_rough, max_rough_beside);
  const uint64_t all = (cover_nx * cover_ny == 64) ? ~uint64_t{0} : ((uint64_t{1} << (cover_nx * cover_ny)) - 1);
  if (n < min_points || covered != all) {
    a.reason = TaReason::Hole;
    forgive(a);
    return a;
  }
  const Eigen::Vector3d mean = sum / n;
  const Eigen::Matrix3d cov = sq / n - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  Eigen::Vector3d normal = es.eigenvectors().col(0);
  if (normal.z() < 0) normal = -normal;
  // Body-frame normal: R = Rz(yaw) Ry(pitch) Rx(roll) maps e_z to the normal, so
  // Rz(-yaw) n = (cos r sin p, -sin r, cos r cos p).
  const double bx = c * normal.x() + s * normal.y(), by = -s * normal.x() + c * normal.y(), bz = normal.z();
  a.pose.pitch = std::atan2(bx, bz);
  a.pose.roll = std::atan2(-by, std::hypot(bx, bz));
  a.pose.z = zs + mean.z() + (normal.x() * mean.x() + normal.y() * mean.y()) / std::max(1e-9, normal.z());
  if (above > 0) a.reason = TaReason::Obstacle;
  else if (std::abs(a.pose.roll) >= vehicle_.roll_limit) a.reason = TaReason::Roll;
  else if (a.pose.pitch <= vehicle_.pitch_min || a.pose.pitch >= vehicle_.pitch_max) a.reason = TaReason::Pitch;
  else if (a.roughness > vehicle_.roughness_limit) a.reason = TaReason::Rough;
  else if (clearance && body_contact(patch, normal, mean)) a.reason = TaReason::Clearance;
  else a.reason = TaReason::Traversable;
  a.traversable = a.reason == TaReason::Traversable;
  forgive(a);
  return a;
}

bool TerrainAssessor::body_contact(const std::vector<std::array<double, 5>>& patch, const Eigen::Vector3d& normal,
                                   const Eigen::Vector3d& mean) const {
  const VehicleModel& v = vehicle_;
  const double wu = v.wheelbase / 2, wv = v.track / 2, r = v.tyre_radius, hw = v.tyre_width / 2;
  // Heights above the fitted plane; each tyre rests on the highest point under it.
  double support[4] = {0, 0, 0, 0};  // front-left, front-right, rear-left, rear-right
  bool touched[4] = {false, false, false, false};
  const auto height = [&](const std::array<double, 5>& p) {
    return normal.dot(Eigen::Vector3d(p[2], p[3], p[4]) - mean);
  };
  const auto tyre = [&](double u, double vv) {  // index of the tyre whose contact region holds (u, v), or -1
    const int front = std::abs(u - wu) <= r ? 0 : (std::abs(u + wu) <= r ? 2 : -1);
    const int side = std::abs(vv - wv) <= hw ? 0 : (std::abs(vv + wv) <= hw ? 1 : -1);
    return front < 0 || side < 0 ? -1 : front + side;
  };
  for (const auto& p : patch) {
    const int t = tyre(p[0], p[1]);
    if (t < 0) continue;
    const double h = height(p);
    support[t] = touched[t] ? std::max(support[t], h) : h;
    touched[t] = true;
  }
  // The chassis plane through the four supports (least squares: mean, front-rear and left-right slopes).
  const double c0 = (support[0] + support[1] + support[2] + support[3]) / 4;
  const double cu = ((support[0] + support[1]) - (support[2] + support[3])) / (2 * v.wheelbase);
  const double cv = ((support[0] + support[2]) - (support[1] + support[3])) / (2 * v.track);
  for (const auto& p : patch) {
    const double u = p[0], vv = p[1];
    // Under the chassis (as wide as the track, as long as the footprint), not under a tyre.
    const bool under = std::abs(vv) <= wv && tyre(u, vv) < 0;
    if (under && height(p) > c0 + cu * u + cv * vv + v.ground_clearance) return true;
  }
  return false;
}

void TerrainAssessor::forgive_footprint(const Eigen::Vector3d& centre, double radius) {
  forgiven_centre_ = centre;
  forgiven_radius_ = radius;
}

void TerrainAssessor::forgive(Assessment& a) const {
  if (a.traversable || !forgiven_centre_) return;
  const Eigen::Vector3d& c = *forgiven_centre_;
  if (std::hypot(a.pose.x - c.x(), a.pose.y - c.y()) <= forgiven_radius_ && std::abs(a.pose.z - c.z()) <= vehicle_.patch_band)
    a.traversable = a.forgiven = true;
}

EdgeCheck TerrainAssessor::check_edge(const Pose& a, double bx, double by, double spacing, bool check_between,
                                      std::optional<double> end_z) const {
  EdgeCheck out;
  const double len = std::hypot(bx - a.x, by - a.y);
  const double yaw = len > 1e-9 ? std::atan2(by - a.y, bx - a.x) : a.yaw;
  // TA at (x, y) on the surface found below the previous sample's height; returns that
  // surface height, or nullopt (and records the failure) when the sample fails.
  const auto sample = [&](double x, double y, double z_prev, double step) -> std::optional<double> {
    ++out.samples;
    const double from = cast_height(z_prev, step);
    auto hit = map_->caster().surface_below(x, y, from, from - z_prev + max_drop(step));
    if (!hit) {
      ++evaluations_;
      out.ok = false;
      out.failure = Assessment{};
      out.failure.reason = map_->bounds().contains_xy(x, y) ? TaReason::Hole : TaReason::OffMap;
      out.failure.pose.x = x;
      out.failure.pose.y = y;
      out.failure.pose.yaw = yaw;
      return std::nullopt;
    }
    Assessment t = assess_at(x, y, *hit, yaw);
    if (!t.traversable) {
      out.ok = false;
      out.failure = t;
      return std::nullopt;
    }
    return static_cast<double>(*hit);
  };
  // The surface followed reached b on another level than b's own (e.g. under a deck).
  const auto arrived = [&](double z) {
    out.end_z = z;
    if (end_z && !same_level(z, *end_z)) {
      out.ok = false;
      out.failure = Assessment{};
      out.failure.reason = TaReason::LevelChange;
      out.failure.pose = Pose{bx, by, z, 0, 0, yaw};
    }
  };
  if (!check_between) {
    if (auto hit = sample(bx, by, a.z, len)) arrived(*hit);
    return out;
  }
  const int n = std::max(1, static_cast<int>(std::ceil(len / spacing)));
  const double step = len / n;
  double z = a.z;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    auto hit = sample(a.x + t * (bx - a.x), a.y + t * (by - a.y), z, i == 0 ? 0.0 : step);
    if (!hit) return out;
    z = *hit;
  }
  arrived(z);
  return out;
}

}  // namespace muons
