#include "muons/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "muons/error.hpp"
#include "phases.hpp"

namespace muons {

const char* plan_outcome_name(PlanOutcome outcome) {
  switch (outcome) {
    case PlanOutcome::Success: return "success";
    case PlanOutcome::StartOffMap: return "start_off_map";
    case PlanOutcome::GoalOffMap: return "goal_off_map";
    case PlanOutcome::StartUntraversable: return "start_untraversable";
    case PlanOutcome::GoalUntraversable: return "goal_untraversable";
    case PlanOutcome::NoPath: return "no_path";
    case PlanOutcome::TimedOut: return "timed_out";
    case PlanOutcome::Cancelled: return "cancelled";
  }
  return "unknown";
}

void PlanOptions::validate() const {
  const auto pos = [](const char* f, double v) {
    if (!std::isfinite(v) || v <= 0) throw InputError(std::string("options.") + f, "must be a finite number > 0");
  };
  pos("edge_spacing", edge_spacing);
  pos("lto_segment", lto_segment);
  if (birrt_max_iterations <= 0) throw InputError("options.birrt_max_iterations", "must be > 0");
  if (rrtstar_max_iterations < 0) throw InputError("options.rrtstar_max_iterations", "must be >= 0");
  if (lto_max_iterations < 0) throw InputError("options.lto_max_iterations", "must be >= 0");
  if (!std::isfinite(lto_shrink) || lto_shrink <= 0 || lto_shrink >= 1)
    throw InputError("options.lto_shrink", "must be in (0, 1)");
  if (!std::isfinite(w_curvature) || w_curvature < 0) throw InputError("options.w_curvature", "must be >= 0");
  if (!std::isfinite(w_traversability) || w_traversability < 0)
    throw InputError("options.w_traversability", "must be >= 0");
  if (!std::isfinite(time_budget_s) || time_budget_s < 0) throw InputError("options.time_budget_s", "must be >= 0");
  validate_refine_time(refine_time_s, "options.refine_time_s");
  validate_turn_weight(w_turn, "options.w_turn");
}

void PlanOptions::validate_turn_weight(double w, const std::string& field) {
  if (!std::isfinite(w) || w < 0 || w > kMaxTurnWeight)
    throw InputError(field, "must be a finite number in [0, " + std::to_string(static_cast<int>(kMaxTurnWeight)) + "] (m per rad)");
}

void PlanOptions::validate_refine_time(double seconds, const std::string& field) {
  if (!std::isfinite(seconds) || seconds < 0 || seconds > kMaxRefineTimeS)
    throw InputError(field, "must be a finite number in [0, " + std::to_string(static_cast<int>(kMaxRefineTimeS)) + "] (s)");
}

double path_length(const Path3& path) {
  double len = 0;
  for (std::size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).norm();
  return len;
}

Path3 densify(const PhaseContext& ctx, const Path3& in, double segment) {
  Path3 out{in.front()};
  for (std::size_t i = 1; i < in.size(); ++i) {
    const Eigen::Vector3d &a = in[i - 1], &b = in[i];
    const double len = (b - a).head<2>().norm();
    const int n = static_cast<int>(std::ceil(len / segment));
    Path3 mid;
    double z = a.z();
    for (int k = 1; k < n; ++k) {
      const Eigen::Vector2d xy = a.head<2>() + (b - a).head<2>() * (static_cast<double>(k) / n);
      const double from = ctx.ta.cast_height(z, len / n);
      auto hit = ctx.ta.map().caster().surface_below(xy.x(), xy.y(), from, from - z + ctx.ta.max_drop(len / n));
      if (!hit) {
        mid.clear();
        break;
      }
      z = *hit;
      mid.emplace_back(xy.x(), xy.y(), z);
    }
    out.insert(out.end(), mid.begin(), mid.end());
    out.push_back(b);
  }
  return out;
}

std::optional<double> PhaseContext::connect(const Eigen::Vector3d& q, const Eigen::Vector2d& n, bool forward) const {
  const double len = (n - q.head<2>()).norm();
  const double from = ta.cast_height(q.z(), len);
  auto hit = ta.map().caster().surface_below(n.x(), n.y(), from, from - q.z() + ta.max_drop(len));
  if (!hit) return std::nullopt;
  const Eigen::Vector3d v(n.x(), n.y(), *hit);
  if (!request.options.check_edges) {  // the paper's behaviour: the new vertex alone, heading as driven
    const double yaw = forward ? std::atan2(n.y() - q.y(), n.x() - q.x()) : std::atan2(q.y() - n.y(), q.x() - n.x());
    if (!ta.assess_at(n.x(), n.y(), v.z(), yaw).traversable) return std::nullopt;
    return v.z();
  }
  if (!(forward ? edge_ok(q, v) : edge_ok(v, q))) return std::nullopt;
  return v.z();
}

std::optional<Eigen::Vector3d> PhaseContext::steer(const Eigen::Vector3d& q, const Eigen::Vector2d& n, bool forward,
                                                   double min_len) const {
  const Eigen::Vector2d d = n - q.head<2>();
  const double len = d.norm();
  if (len < min_len) return std::nullopt;
  const double yaw = forward ? std::atan2(d.y(), d.x()) : std::atan2(-d.y(), -d.x());
  const int steps = std::max(1, static_cast<int>(std::ceil(len / request.options.edge_spacing)));
  const double step = len / steps;
  std::vector<double> z{q.z()};  // surface height of every sample that passed
  for (int i = 1; i <= steps; ++i) {
    const Eigen::Vector2d p = q.head<2>() + d * (static_cast<double>(i) / steps);
    const double from = ta.cast_height(z.back(), step);
    auto hit = ta.map().caster().surface_below(p.x(), p.y(), from, from - z.back() + ta.max_drop(step));
    if (!hit || !ta.assess_at(p.x(), p.y(), *hit, yaw).traversable) break;
    z.push_back(*hit);
  }
  // Stop a vehicle length short of the first failing pose: a vertex right against an obstacle
  // passes TA facing it but rarely any other way, and would attract every later extension.
  int last = static_cast<int>(z.size()) - 1;
  if (last < steps) last = std::max(0, last - static_cast<int>(std::ceil(ta.vehicle().length / step - 1e-9)));
  if (last * step < min_len) return std::nullopt;
  const Eigen::Vector2d p = q.head<2>() + d * (static_cast<double>(last) / steps);
  const Eigen::Vector3d v(p.x(), p.y(), z[last]);
  // Driven the other way (goal tree) the surface is followed from v: check it that way too.
  if (!(forward ? edge_ok(q, v) : edge_ok(v, q))) return std::nullopt;
  return v;
}

bool PhaseContext::edge_ok(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  const PlanOptions& o = request.options;
  if ((b - a).head<2>().norm() < 1e-9) return ta.same_level(a.z(), b.z());
  // Both modes follow the surface from a and must arrive on b's level; the paper's mode
  // assesses only b, ours every edge_spacing m.
  return ta.check_edge(Pose{a.x(), a.y(), a.z(), 0, 0, 0}, b.x(), b.y(), o.edge_spacing, o.check_edges, b.z()).ok;
}

namespace {

double yaw_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(b.y() - a.y(), b.x() - a.x());
}

// Waypoints as 3D poses: each takes the heading of its outgoing segment (the goal keeps
// its requested yaw, or its incoming heading) and the roll, pitch and z TA gives there.
std::vector<Pose> to_poses(const TerrainAssessor& ta, const Path3& path, std::optional<double> goal_yaw) {
  std::vector<Pose> out;
  for (std::size_t i = 0; i < path.size(); ++i) {
    double yaw;
    if (i + 1 < path.size()) yaw = yaw_between(path[i], path[i + 1]);
    else if (goal_yaw) yaw = *goal_yaw;
    else yaw = path.size() > 1 ? yaw_between(path[i - 1], path[i]) : 0.0;
    const Assessment a = ta.assess_at(path[i].x(), path[i].y(), path[i].z(), yaw);
    Pose p = a.pose;
    if (a.reason == TaReason::Hole || a.reason == TaReason::OffMap || a.reason == TaReason::Sparse) p.z = path[i].z();
    out.push_back(p);
  }
  return out;
}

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

}  // namespace

PlanResult plan(std::shared_ptr<const TerrainMap> map, const PlanRequest& req, const std::atomic<bool>* cancel) {
  PlanControl control;
  control.cancel = cancel;
  return plan(std::move(map), req, control);
}

namespace {

// Time a refinement leaves before an RPC deadline for the reply to reach the client.
constexpr auto kReplyMargin = std::chrono::milliseconds(20);

// Planning in the map's local frame (the points' own coordinates; see TerrainMap::origin).
PlanResult plan_local(std::shared_ptr<const TerrainMap> map, const PlanRequest& req, const PlanControl& control) {
  const auto t0 = std::chrono::steady_clock::now();
  req.params.validate();
  req.options.validate();
  for (const auto* e : {&req.start, &req.goal}) {
    const char* which = e == &req.start ? "start" : "goal";
    if (!std::isfinite(e->x) || !std::isfinite(e->y)) throw InputError(which, "x and y must be finite numbers");
    if (e->z && !std::isfinite(*e->z)) throw InputError(std::string(which) + ".z", "must be a finite number");
    if (e->yaw && !std::isfinite(*e->yaw)) throw InputError(std::string(which) + ".yaw", "must be a finite number");
  }
  if (!std::isfinite(req.goal_tolerance) || req.goal_tolerance < 0)
    throw InputError("goal_tolerance", "must be a finite number >= 0 (m)");
  TerrainAssessor ta(std::move(map), req.vehicle);  // validates the vehicle and the map's density
  std::optional<StopCondition::Clock::time_point> deadline = control.deadline, budget_end;
  if (req.options.time_budget_s > 0) {
    budget_end = StopCondition::Clock::now() + std::chrono::duration_cast<StopCondition::Clock::duration>(
                                                   std::chrono::duration<double>(req.options.time_budget_s));
    deadline = deadline ? std::min(*deadline, *budget_end) : *budget_end;
  }
  const StopCondition stop(deadline, control.cancel, control.is_cancelled);
  Rng rng(req.seed);
  const PhaseContext ctx{ta, req, stop, rng};

  PlanResult res;
  Path3 latest;  // the newest phase's path: the result's waypoints
  const auto finish = [&](PlanOutcome outcome) -> PlanResult& {
    if (!latest.empty()) res.waypoints = to_poses(ta, latest, req.goal.yaw);
    res.outcome = outcome;
    res.ta_evaluations = ta.evaluations();
    res.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return res;
  };

  // The endpoints: on the surface (the requested level, or the top one), traversable; a goal
  // that fails TA may give way to the nearest pose within goal_tolerance that passes, and a
  // start that fails may be forgiven (the vehicle is already there).
  const double straight_yaw = std::atan2(req.goal.y - req.start.y, req.goal.x - req.start.x);
  Eigen::Vector3d ends[2];
  for (int e = 0; e < 2; ++e) {
    const PlanEndpoint& ep = e == 0 ? req.start : req.goal;
    const std::string which = e == 0 ? "start" : "goal";
    if (!ta.map().bounds().contains_xy(ep.x, ep.y)) {
      res.message = which + " is outside the map's extent";
      return finish(e == 0 ? PlanOutcome::StartOffMap : PlanOutcome::GoalOffMap);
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
    } else if (e == 0 && req.allow_untraversable_start && z) {
      // The vehicle stands there: poses whose footprint overlaps the start's (centres within
      // one footprint diagonal) pass; anything beyond is checked.
      ta.forgive_footprint({ep.x, ep.y, *z}, std::hypot(req.vehicle.length, req.vehicle.width));
      ends[e] = {ep.x, ep.y, *z};
      res.start_forgiven = true;
      res.message = why + "; allowed (allow_untraversable_start): its footprint is not checked";
    } else if (e == 1 && req.goal_tolerance > 0) {
      const std::optional<Substitute> sub = nearest_traversable(ta, ep, z, yaw, req.goal_tolerance, ends[0]);
      if (!sub) {
        res.message = why + "; no traversable pose on its level within " + format_metres(req.goal_tolerance);
        return finish(PlanOutcome::GoalUntraversable);
      }
      const Pose& at = sub->assessment.pose;
      const double offset = std::hypot(at.x - ep.x, at.y - ep.y);
      ends[e] = {at.x, at.y, sub->surface_z};
      res.goal_substitute = at;
      res.message += (res.message.empty() ? "" : "; ") + why + "; planned to the nearest traversable pose, " +
                     format_metres(offset) + " away";
    } else {
      res.message = why;
      return finish(e == 0 ? PlanOutcome::StartUntraversable : PlanOutcome::GoalUntraversable);
    }
  }

  const auto stopped_outcome = [&] { return stop.cancelled() ? PlanOutcome::Cancelled : PlanOutcome::TimedOut; };
  const auto starting = [&](const char* phase) {
    if (control.on_progress) control.on_progress(PlanProgress{phase, false, {}});
  };
  const auto elapsed_ms = [&] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  const auto report = [&](const char* phase, const Path3& path) {
    if (control.on_improvement)
      control.on_improvement(PathImprovement{phase, path_length(path), elapsed_ms(), to_poses(ta, path, req.goal.yaw)});
  };
  const auto record = [&](const PhaseOutput& p) {
    res.phases.push_back(p.stats);
    if (control.on_progress) control.on_progress(PlanProgress{p.stats.name, true, p.stats});
    if (!p.path.empty()) {
      latest = p.path;
      res.path_length = p.stats.path_length;
      if (p.stats.name != "refine") report(p.stats.name.c_str(), p.path);  // refine reports as it goes
    }
  };
  starting("bi-rrt");
  PhaseOutput bi = run_bi_rrt(ctx, ends[0], ends[1]);
  record(bi);
  if (bi.end == PhaseEnd::Stopped) {
    res.message = "stopped during bi-rrt";
    return finish(stopped_outcome());
  }
  if (bi.end == PhaseEnd::Failed) {
    res.message = "bi-rrt found no path within " + std::to_string(req.options.birrt_max_iterations) + " iterations";
    return finish(PlanOutcome::NoPath);
  }
  starting("rrt*");
  PhaseOutput star = run_rrt_star(ctx, bi.path);
  record(star);
  if (star.end == PhaseEnd::Stopped) {
    res.message = "stopped during rrt*; waypoints hold its best path so far";
    return finish(stopped_outcome());
  }
  starting("lto");
  PhaseOutput lto = run_lto(ctx, star.path);
  record(lto);
  if (lto.end == PhaseEnd::Stopped) {
    res.message = "stopped during lto; waypoints hold its best path so far";
    return finish(stopped_outcome());
  }
  // The paper's three phases are done. With time budget left, or a refinement time, refine
  // (edge-checked plans only: the paper's waypoint-only check would let shortcuts cross
  // anything). An RPC deadline bounds it, with time left to send the reply.
  std::optional<StopCondition::Clock::time_point> refine_until = budget_end;
  if (req.options.refine_time_s > 0) {
    const auto after_lto = StopCondition::Clock::now() + std::chrono::duration_cast<StopCondition::Clock::duration>(
                                                              std::chrono::duration<double>(req.options.refine_time_s));
    refine_until = refine_until ? std::min(*refine_until, after_lto) : after_lto;
  }
  if (refine_until && req.options.check_edges) {
    auto refine_end = *refine_until;
    if (control.deadline) refine_end = std::min(refine_end, *control.deadline - kReplyMargin);
    const StopCondition refine_stop(refine_end, control.cancel, control.is_cancelled);
    const PhaseContext refine_ctx{ta, req, refine_stop, rng};
    starting("refine");
    PhaseOutput refined = run_refine(refine_ctx, lto.path, [&](const Path3& p) { report("refine", p); });
    record(refined);
    if (refined.end == PhaseEnd::Stopped) {
      res.message = "cancelled during refine; waypoints hold its best path so far";
      return finish(PlanOutcome::Cancelled);
    }
  }
  return finish(PlanOutcome::Success);
}

void shift(Pose& p, const Eigen::Vector3d& by) {
  p.x += by.x();
  p.y += by.y();
  p.z += by.z();
}

}  // namespace

PlanResult plan(std::shared_ptr<const TerrainMap> map, const PlanRequest& req, const PlanControl& control) {
  const Eigen::Vector3d origin = map->origin();
  if (origin.isZero()) return plan_local(std::move(map), req, control);
  // The request and the result are in the map file's frame; the planner works in the map's.
  PlanRequest local = req;
  for (PlanEndpoint* e : {&local.start, &local.goal}) {
    e->x -= origin.x();
    e->y -= origin.y();
    if (e->z) *e->z -= origin.z();
  }
  PlanControl shifted = control;
  if (control.on_improvement)
    shifted.on_improvement = [&](const PathImprovement& i) {
      PathImprovement out = i;
      for (Pose& w : out.waypoints) shift(w, origin);
      control.on_improvement(out);
    };
  PlanResult res = plan_local(std::move(map), local, shifted);
  for (Pose& w : res.waypoints) shift(w, origin);
  if (res.goal_substitute) shift(*res.goal_substitute, origin);
  if (res.start_assessment) shift(res.start_assessment->pose, origin);
  if (res.goal_assessment) shift(res.goal_assessment->pose, origin);
  return res;
}

int first_invalid_segment(const TerrainAssessor& ta, const std::vector<Pose>& path, double edge_spacing) {
  // Each waypoint on the surface under it (the pose z is the fitted plane's); every segment
  // must follow the surface from one to the next, arriving on the next one's level.
  const auto surface = [&](const Pose& p) { return ta.surface_near(p.x, p.y, p.z); };
  std::optional<double> z = path.empty() ? std::nullopt : surface(path[0]);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const std::optional<double> next = surface(path[i + 1]);
    if (!z || !next) return static_cast<int>(i);
    Pose a = path[i];
    a.z = *z;
    if (!ta.check_edge(a, path[i + 1].x, path[i + 1].y, edge_spacing, true, *next).ok) return static_cast<int>(i);
    z = next;
  }
  return -1;
}

}  // namespace muons
