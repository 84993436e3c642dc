#include "endpoints.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "muons/error.hpp"

namespace muons {
namespace {

std::string format_metres(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f m", m);
  return buf;
}

// The surface under an endpoint: on the level its z names, or the top one.
std::optional<double> endpoint_surface(const TerrainAssessor& ta, const PlanEndpoint& ep) {
  return ep.z ? ta.surface_near(ep.x, ep.y, *ep.z) : ta.map().surface_z(ep.x, ep.y);
}

struct Substitute {
  Assessment assessment;
  double surface_z;  // the surface under it (the assessment's z is the fitted plane's)
};

// The surface at (x, y) on the level of (x0, y0, z0): followed outward in small steps, each
// cast within the climb or drop the vehicle could make over it (as the edge check does), so a
// deck's edge does not lead down to the ground below. Gaps (a hole in the scan) are crossed
// at the last height found; nullopt when (x, y) itself has no surface on that level.
std::optional<double> follow_level(const TerrainAssessor& ta, double x0, double y0, double z0, double x, double y) {
  const double len = std::hypot(x - x0, y - y0);
  const int n = std::max(1, static_cast<int>(std::ceil(len / 0.1)));
  double z = z0;
  int since = 1;  // steps since the surface was last found
  std::optional<float> hit;
  for (int i = 1; i <= n; ++i) {
    const double t = static_cast<double>(i) / n, d = since * len / n;
    const double from = ta.cast_height(z, d);
    hit = ta.map().caster().surface_below(x0 + t * (x - x0), y0 + t * (y - y0), from, from - z + ta.max_drop(d));
    if (hit) {
      z = *hit;
      since = 1;
    } else {
      ++since;
    }
  }
  if (!hit) return std::nullopt;
  return z;
}

// Goal tolerance: the nearest pose within `tolerance` of the goal (rings `step` apart,
// nearest first; on a ring the directions closest to the start first) that passes TA with
// the goal's heading, on the goal's level (its surface, or the requested z, followed
// outward; with neither, the top surface).
std::optional<Substitute> nearest_traversable(const TerrainAssessor& ta, const PlanEndpoint& goal,
                                              std::optional<double> goal_z, double yaw, double tolerance,
                                              const Eigen::Vector3d& start) {
  const double step = std::max({0.1, 2.0 * ta.map().stats().spacing, tolerance / 40});
  const std::optional<double> level = goal_z ? goal_z : goal.z;
  const double toward = std::atan2(start.y() - goal.y, start.x() - goal.x);
  for (double r = step; r <= tolerance + 1e-9; r += step) {
    const int n = std::max(8, static_cast<int>(std::ceil(2 * M_PI * r / step)));
    for (int k = 0; k < n; ++k) {
      // 0, +1, -1, +2, -2, ... steps around the ring from the direction of the start.
      const int m = (k + 1) / 2 * (k % 2 ? 1 : -1);
      const double th = toward + 2 * M_PI * m / n;
      const double x = goal.x + r * std::cos(th), y = goal.y + r * std::sin(th);
      if (!ta.map().bounds().contains_xy(x, y)) continue;
      const std::optional<double> z = level ? follow_level(ta, goal.x, goal.y, *level, x, y) : ta.map().surface_z(x, y);
      if (!z) continue;
      const Assessment a = ta.assess_at(x, y, *z, yaw);
      if (a.traversable) return Substitute{a, *z};
    }
  }
  return std::nullopt;
}

// The surface point nearest (x, y) within `radius` (rings 5 cm apart; on the endpoint's
// level when it names one, else the top surface), for a start in a hole of the scan.
std::optional<Eigen::Vector3d> surface_within(const TerrainAssessor& ta, const PlanEndpoint& ep, double radius) {
  for (double r = 0.05; r <= radius + 1e-9; r += 0.05) {
    const int n = std::max(8, static_cast<int>(std::ceil(2 * M_PI * r / 0.05)));
    for (int k = 0; k < n; ++k) {
      const double x = ep.x + r * std::cos(2 * M_PI * k / n), y = ep.y + r * std::sin(2 * M_PI * k / n);
      const std::optional<double> z = ep.z ? ta.surface_near(x, y, *ep.z) : ta.map().surface_z(x, y);
      if (z) return Eigen::Vector3d(x, y, *z);
    }
  }
  return std::nullopt;
}

// An endpoint that fails: the nearest pose within PlanResult::kNearestPassingRadius that
// passes, into the result and its message, so a caller knows where to ask instead.
void say_nearest_passing(const TerrainAssessor& ta, const PlanEndpoint& ep, std::optional<double> z, double yaw,
                         const Eigen::Vector3d& toward, PlanResult& res) {
  const std::optional<Substitute> near = nearest_traversable(ta, ep, z, yaw, PlanResult::kNearestPassingRadius, toward);
  if (!near) {
    res.message += "; no pose on its level within " + format_metres(PlanResult::kNearestPassingRadius) + " passes";
    return;
  }
  const Pose& at = near->assessment.pose;
  res.nearest_passing = at;
  char buf[120];
  std::snprintf(buf, sizeof buf, "; the nearest pose that passes is %.2f m away, at (%.2f, %.2f)",
                std::hypot(at.x - ep.x, at.y - ep.y), at.x, at.y);
  res.message += buf;
}

}  // namespace

void validate_endpoints(const PlanRequest& req) {
  for (const auto* e : {&req.start, &req.goal}) {
    const char* which = e == &req.start ? "start" : "goal";
    if (!std::isfinite(e->x) || !std::isfinite(e->y)) throw InputError(which, "x and y must be finite numbers");
    if (e->z && !std::isfinite(*e->z)) throw InputError(std::string(which) + ".z", "must be a finite number");
    if (e->yaw && !std::isfinite(*e->yaw)) throw InputError(std::string(which) + ".yaw", "must be a finite number");
  }
  if (!std::isfinite(req.goal_tolerance) || req.goal_tolerance < 0)
    throw InputError("goal_tolerance", "must be a finite number >= 0 (m)");
}

std::optional<PlanOutcome> resolve_endpoints(TerrainAssessor& ta, const PlanRequest& req, PlanResult& res,
                                             Eigen::Vector3d ends[2]) {
  // The endpoints: on the surface (the requested level, or the top one), traversable; a goal
  // that fails TA may give way to the nearest pose within goal_tolerance that passes, and a
  // start that fails may be forgiven (the vehicle is already there).
  const double straight_yaw = std::atan2(req.goal.y - req.start.y, req.goal.x - req.start.x);
  const double forgive_radius = std::hypot(req.vehicle.length, req.vehicle.width);
  std::optional<Eigen::Vector3d> z_near;  // a start with no surface under it: the nearest one
  for (int e = 0; e < 2; ++e) {
    const PlanEndpoint& ep = e == 0 ? req.start : req.goal;
    const std::string which = e == 0 ? "start" : "goal";
    if (!ta.map().bounds().contains_xy(ep.x, ep.y)) {
      res.message = which + " is outside the map's extent";
      return e == 0 ? PlanOutcome::StartOffMap : PlanOutcome::GoalOffMap;
    }
    const std::optional<double> z = endpoint_surface(ta, ep);
    const double yaw = ep.yaw.value_or(straight_yaw);
    Assessment a;
    if (z) {
      a = ta.assess_at(ep.x, ep.y, *z, yaw);
    } else {
      a.reason = TaReason::Hole;
      a.pose = Pose{ep.x, ep.y, ep.z.value_or(0), 0, 0, yaw};
    }
    (e == 0 ? res.start_assessment : res.goal_assessment) = a;
    const std::string why = which + " is untraversable: " + ta_reason_name(a.reason) + (z ? "" : " (no surface under it)");
    if (a.traversable) {
      ends[e] = {ep.x, ep.y, *z};
    } else if (e == 0 && req.allow_untraversable_start && (z || (z_near = surface_within(ta, ep, forgive_radius / 2)))) {
      // The vehicle stands there: poses whose footprint overlaps the start's (centres within
      // one footprint diagonal) pass; anything beyond is checked. With no surface right under
      // it (the lidar's blind spot) the path begins at the nearest surface under its footprint.
      const Eigen::Vector3d at = z ? Eigen::Vector3d(ep.x, ep.y, *z) : *z_near;
      ta.forgive_footprint({ep.x, ep.y, at.z()}, forgive_radius, a);
      ends[e] = at;
      res.start_forgiven = true;
      res.message = why + "; allowed (allow_untraversable_start): its footprint is not checked";
      if (!z) res.message += ", the path begins at the nearest surface, " + format_metres(std::hypot(at.x() - ep.x, at.y() - ep.y)) + " away";
    } else if (e == 1 && req.goal_tolerance > 0) {
      const std::optional<Substitute> sub = nearest_traversable(ta, ep, z, yaw, req.goal_tolerance, ends[0]);
      if (!sub) {
        res.message = why + "; no traversable pose on its level within " + format_metres(req.goal_tolerance);
        if (req.goal_tolerance < PlanResult::kNearestPassingRadius) say_nearest_passing(ta, ep, z, yaw, ends[0], res);
        return PlanOutcome::GoalUntraversable;
      }
      const Pose& at = sub->assessment.pose;
      const double offset = std::hypot(at.x - ep.x, at.y - ep.y);
      ends[e] = {at.x, at.y, sub->surface_z};
      res.goal_substitute = at;
      res.message += (res.message.empty() ? "" : "; ") + why + "; planned to the nearest traversable pose, " +
                     format_metres(offset) + " away";
    } else {
      res.message = why;
      const PlanEndpoint& other = e == 0 ? req.goal : req.start;
      say_nearest_passing(ta, ep, z, yaw, {other.x, other.y, 0}, res);
      return e == 0 ? PlanOutcome::StartUntraversable : PlanOutcome::GoalUntraversable;
    }
  }
  return std::nullopt;
}

}  // namespace muons
