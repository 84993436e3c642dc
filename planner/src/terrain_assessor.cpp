#include "muons/terrain_assessor.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>

#include "muons/error.hpp"

namespace muons {
namespace {
// Point spacings a patch must hold across for every line over it to hold two points or more.
constexpr double kSpacingsAcross = 2.5;
// The patch grows to what the map resolves up to this many times the footprint's size: beyond,
// the map says too little about ground the vehicle's size (a Husky on a 2 m DTM) and is refused.
constexpr double kMaxPatchGrowth = 2.0;
}  // namespace

TerrainAssessor::TerrainAssessor(std::shared_ptr<const TerrainMap> map, VehicleModel vehicle, const TaCriteria& criteria)
    : map_(std::move(map)), vehicle_(vehicle) {
  if (!map_) throw InputError("map", "no map");
  vehicle_.validate();
  for (std::size_t i = 0; i < criteria.size(); ++i) {
    if (!criteria[i]) throw InputError("criteria[" + std::to_string(i) + "]", "is null");
    (criteria[i]->stage() == TaCriterion::Stage::Patch ? patch_criteria_ : pose_criteria_).push_back(criteria[i]);
    gather_points_ = gather_points_ || criteria[i]->needs_points(vehicle_);
  }
  // TA needs 2.5 spacings across the patch (every line across it holds two points or more).
  // The patch is the footprint, grown to that much of the map's own median spacing where the
  // map is coarser than the vehicle (a DTM's posts), and per footprint to the local spacing,
  // up to twice the footprint; where the map is sparser still a footprint is not assessed
  // (Sparse); a map too sparse on 95 % of its area or more is refused, saying how sparse.
  const double resolved = kSpacingsAcross * map_->stats().spacing;
  const bool grow = resolved <= kMaxPatchGrowth * std::min(vehicle_.length, vehicle_.width);
  patch_length_ = grow ? std::max(vehicle_.length, resolved) : vehicle_.length;
  patch_width_ = grow ? std::max(vehicle_.width, resolved) : vehicle_.width;
  max_spacing_ = kMaxPatchGrowth * std::min(vehicle_.length, vehicle_.width) / kSpacingsAcross;
  const double sparse = map_->sparse_fraction(static_cast<float>(max_spacing_));
  if (sparse >= 0.95) {
    const double s = map_->stats().spacing;
    char msg[400];
    std::snprintf(msg, sizeof msg,
                  "point spacing (median %.3f m) is too sparse for the %.2f x %.2f m footprint on %.0f %% of the map: "
                  "terrain assessment needs 2.5 point spacings across the patch (local spacing <= %.3f m), this map "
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

std::optional<double> TerrainAssessor::surface_under(double x, double y, std::optional<double> z_from) const {
  if (!z_from) return map_->surface_z(x, y);
  auto hit = map_->caster().surface_below(x, y, *z_from, *z_from - map_->bounds().min.z() + 1.0);
  if (hit) return *hit;
  return std::nullopt;
}

namespace {

// Cells across a side of the patch: whole cells of about `cell` (two spacings), at most eight,
// none more than a quarter wider than `cell`: rounding down alone made a 2.7 m rover's cells
// 1.35 m on a 0.5 m DTM, wide enough to hold rim points while the footprint's edge overhung
// a hole by 1.2 m.
int coverage_cells(double side, double cell) {
  int n = std::max(1, static_cast<int>(side / cell));
  if (side / n > 1.25 * cell) ++n;
  return std::min(n, 8);
}

}  // namespace

Assessment TerrainAssessor::assess(double x, double y, double yaw, std::optional<double> z_from) const {
  const std::optional<double> z = surface_under(x, y, z_from);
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
  if (!a.traversable || a.forgiven) return a;
  // The vehicle displaced `d` to its left (d < 0: right), on the surface there (the level of
  // this pose), must pass too; the pose itself stays the footprint's.
  const auto passes_beside = [&](double d) {
    const double xs = x - std::sin(yaw) * d, ys = y + std::cos(yaw) * d;
    const auto z = surface_near(xs, ys, zs);
    Assessment b;
    if (z) {
      b = assess_footprint(xs, ys, *z, yaw);
    } else {
      ++evaluations_;
      b.reason = map_->bounds().contains_xy(xs, ys) ? TaReason::Hole : TaReason::OffMap;
    }
    if (b.traversable) return true;
    a.traversable = false;
    a.reason = b.reason;
    a.beside = true;
    forgive(a);
    return false;
  };
  // Drift to either side.
  if (vehicle_.drift_margin > 0 && !(passes_beside(vehicle_.drift_margin) && passes_beside(-vehicle_.drift_margin)))
    return a;
  // A slide downhill: positive roll raises the left side (R = Rz Ry Rx), so the ground falls
  // to the right.
  const double slide = vehicle_.slide_per_roll * std::abs(a.pose.roll);
  if (slide > 1e-3) passes_beside(a.pose.roll > 0 ? -slide : slide);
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
  for (const KeepOutZone& z : keep_out_)
    if (footprint_in_zone(z, x, y, c, s, vehicle_.length, vehicle_.width)) {
      a.reason = TaReason::KeepOut;
      return a;
    }
  // The criteria's demands follow the map's local spacing; where it is too sparse for this
  // footprint the ground is unknown, not judged.
  const double sp = map_->spacing_at(x, y);
  if (sp > max_spacing_) {
    a.reason = TaReason::Sparse;
    forgive(a);
    return a;
  }
  const double resolved = kSpacingsAcross * sp;  // the least patch the local spacing carries a plane on
  const double patch_length = std::max(patch_length_, resolved), patch_width = std::max(patch_width_, resolved);
  const double hl = patch_length / 2, hw = patch_width / 2;
  const double cw = hw + vehicle_.tracking_margin;  // half the corridor's width
  const double ex = std::abs(c) * hl + std::abs(s) * cw, ey = std::abs(s) * hl + std::abs(c) * cw;
  const double band_top = zs + vehicle_.patch_band;
  const ArrayView<Point> pts = map_->points();
  const ArrayView<float> rough = map_->roughness();
  // The footprint's points in the vehicle frame, and what the corridor beside it adds.
  // The coverage grid: cells of about two spacings (an empty one is a hole or the map edge).
  const double cover_cell = std::max(2.0 * sp, 0.15);
  const int cover_nx = coverage_cells(patch_length, cover_cell);
  const int cover_ny = coverage_cells(patch_width, cover_cell);
  uint64_t covered = 0;
  thread_local std::vector<FootprintPoint> under;  // only when a criterion reads the points
  under.clear();
  const bool gather = gather_points_;
  int n = 0, above = 0;
  double max_rough = 0;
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
        max_rough = std::max(max_rough, static_cast<double>(rough[k]));
        if (std::abs(v) > hw) return;  // beside the footprint, in the tracking corridor: its steps only
        const Eigen::Vector3d d(dx, dy, p.z() - zs);
        ++n;
        sum += d;
        sq.noalias() += d * d.transpose();
        if (gather) under.push_back({u, v, d, rough[k]});
        const int ci = std::min(cover_nx - 1, static_cast<int>((u + hl) / patch_length * cover_nx));
        const int cj = std::min(cover_ny - 1, static_cast<int>((v + hw) / patch_width * cover_ny));
        covered |= uint64_t{1} << (cj * cover_nx + ci);
      });
  a.points = n;
  a.roughness = max_rough;
  Footprint f{vehicle_, x, y, zs, yaw, sp, n, under, above, max_rough, cover_nx, cover_ny, covered, nullptr,
              patch_length, patch_width};
  const auto first_failing = [&](const TaCriteria& list) -> const TaCriterion* {
    for (const auto& criterion : list)
      if (criterion->fails(f)) return criterion.get();
    return nullptr;
  };
  const TaCriterion* failed = n < 3 ? nullptr : first_failing(patch_criteria_);
  if (n < 3 || failed) {  // a plane needs three points
    a.reason = failed ? failed->reason() : TaReason::Hole;
    forgive(a);
    return a;
  }
  PlaneFit fit;
  fit.mean = sum / n;
  const Eigen::Matrix3d cov = sq / n - fit.mean * fit.mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  fit.normal = es.eigenvectors().col(0);
  if (fit.normal.z() < 0) fit.normal = -fit.normal;
  // Body-frame normal: R = Rz(yaw) Ry(pitch) Rx(roll) maps e_z to the normal, so
  // Rz(-yaw) n = (cos r sin p, -sin r, cos r cos p).
  const Eigen::Vector3d& nv = fit.normal;
  const double bx = c * nv.x() + s * nv.y(), by = -s * nv.x() + c * nv.y(), bz = nv.z();
  fit.pitch = std::atan2(bx, bz);
  fit.roll = std::atan2(-by, std::hypot(bx, bz));
  a.pose.pitch = fit.pitch;
  a.pose.roll = fit.roll;
  a.pose.z = zs + fit.mean.z() + (nv.x() * fit.mean.x() + nv.y() * fit.mean.y()) / std::max(1e-9, nv.z());
  f.fit = &fit;
  failed = first_failing(pose_criteria_);
  a.reason = failed ? failed->reason() : TaReason::Traversable;
  a.traversable = !failed;
  forgive(a);
  return a;
}

namespace {
// The angle between a pose's up axis and the vertical: the same whatever its heading.
double tilt(const Pose& p) { return std::acos(std::clamp(std::cos(p.roll) * std::cos(p.pitch), -1.0, 1.0)); }
}  // namespace

void TerrainAssessor::forgive_footprint(const Eigen::Vector3d& centre, double radius, const Assessment& start) {
  forgiven_centre_ = centre;
  forgiven_radius_ = radius;
  forgiven_tilt_ = tilt(start.pose);
}

void TerrainAssessor::forgive_footprint(const Eigen::Vector3d& centre, double radius) {
  forgiven_centre_ = centre;
  forgiven_radius_ = radius;
  forgiven_tilt_ = M_PI;
}

void TerrainAssessor::forgive(Assessment& a) const {
  if (a.traversable || !forgiven_centre_ || a.reason == TaReason::KeepOut) return;
  if ((a.reason == TaReason::Roll || a.reason == TaReason::Pitch) && tilt(a.pose) > forgiven_tilt_) return;
  const Eigen::Vector3d& c = *forgiven_centre_;
  if (std::hypot(a.pose.x - c.x(), a.pose.y - c.y()) <= forgiven_radius_ && std::abs(a.pose.z - c.z()) <= vehicle_.patch_band)
    a.traversable = a.forgiven = true;
}

TerrainAssessor::Walk TerrainAssessor::walk_edge(const Pose& a, double bx, double by, double spacing, double yaw,
                                                 int first,
                                                 const std::function<void(int, double, const Assessment&)>& passed) const {
  Walk w;
  const double len = std::hypot(bx - a.x, by - a.y);
  w.steps = std::max(1, static_cast<int>(std::ceil(len / spacing)));
  const double step = len / w.steps;
  double z = a.z;
  w.end_z = z;
  for (int i = first; i <= w.steps; ++i) {
    const double t = static_cast<double>(i) / w.steps;
    const double x = i == w.steps ? bx : a.x + t * (bx - a.x), y = i == w.steps ? by : a.y + t * (by - a.y);
    const double d = i == 0 ? 0.0 : step;  // how far from the height cast from
    const double from = cast_height(z, d);
    const auto hit = map_->caster().surface_below(x, y, from, from - z + max_drop(d));
    if (!hit) {
      w.missed = true;
      w.failure = Assessment{};
      w.failure->reason = map_->bounds().contains_xy(x, y) ? TaReason::Hole : TaReason::OffMap;
      w.failure->pose.x = x;
      w.failure->pose.y = y;
      w.failure->pose.yaw = yaw;
      return w;
    }
    const Assessment s = assess_at(x, y, *hit, yaw);
    if (!s.traversable) {
      w.failure = s;
      return w;
    }
    z = w.end_z = *hit;
    if (passed) passed(i, z, s);
  }
  return w;
}

double TerrainAssessor::ta_cost(const Assessment& a) const {
  return muons::ta_cost(vehicle_, a.pose.roll, a.pose.pitch, a.roughness);
}

EdgeCheck TerrainAssessor::check_edge(const Pose& a, double bx, double by, double spacing, bool check_between,
                                      std::optional<double> end_z) const {
  EdgeCheck out;
  const double len = std::hypot(bx - a.x, by - a.y);
  const double yaw = len > 1e-9 ? std::atan2(by - a.y, bx - a.x) : a.yaw;
  // Without checks between, b alone: one step the whole length.
  double cost = 0;
  const Walk w = walk_edge(a, bx, by, check_between ? spacing : std::max(len, 1e-300), yaw, check_between ? 0 : 1,
                           [&](int, double, const Assessment& s) {
                             ++out.samples;
                             cost += ta_cost(s);
                           });
  if (w.failure) {
    ++out.samples;
    if (w.missed) ++evaluations_;  // a sample without surface is a hole verdict
    out.ok = false;
    out.failure = *w.failure;
    return out;
  }
  out.ta_cost = out.samples > 0 ? cost / out.samples : 0.0;
  // The surface followed reached b on another level than b's own (e.g. under a deck).
  out.end_z = w.end_z;
  if (end_z && !same_level(w.end_z, *end_z)) {
    out.ok = false;
    out.failure = Assessment{};
    out.failure.reason = TaReason::LevelChange;
    out.failure.pose = Pose{bx, by, w.end_z, 0, 0, yaw};
  }
  return out;
}

}  // namespace muons
