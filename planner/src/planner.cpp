#include "muons/planner.hpp"

#include <chrono>
#include <cmath>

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
}

double path_length(const Path3& path) {
  double len = 0;
  for (std::size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).norm();
  return len;
}

std::optional<double> PhaseContext::connect(const Eigen::Vector3d& q, const Eigen::Vector2d& n, bool forward) const {
  const double len = (n - q.head<2>()).norm();
  const double from = ta.cast_height(q.z(), len);
  auto hit = ta.map().caster().surface_below(n.x(), n.y(), from, from - q.z() + ta.max_drop(len));
  if (!hit) return std::nullopt;
  const double z = *hit;
  const PlanOptions& o = request.options;
  if (!o.check_edges) {
    const double yaw = forward ? std::atan2(n.y() - q.y(), n.x() - q.x()) : std::atan2(q.y() - n.y(), q.x() - n.x());
    if (!ta.assess_at(n.x(), n.y(), z, yaw).traversable) return std::nullopt;
    return z;
  }
  if (forward) {
    const EdgeCheck e = ta.check_edge(Pose{q.x(), q.y(), q.z(), 0, 0, 0}, n.x(), n.y(), o.edge_spacing);
    if (!e.ok) return std::nullopt;
    return z;
  }
  const EdgeCheck e = ta.check_edge(Pose{n.x(), n.y(), z, 0, 0, 0}, q.x(), q.y(), o.edge_spacing);
  if (!e.ok) return std::nullopt;
  return z;
}

bool PhaseContext::edge_ok(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  const PlanOptions& o = request.options;
  if ((b - a).head<2>().norm() < 1e-9) return true;
  if (!o.check_edges) {
    const double yaw = std::atan2(b.y() - a.y(), b.x() - a.x());
    return ta.assess_at(b.x(), b.y(), b.z(), yaw).traversable;
  }
  return ta.check_edge(Pose{a.x(), a.y(), a.z(), 0, 0, 0}, b.x(), b.y(), o.edge_spacing).ok;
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
    if (a.reason == TaReason::Hole || a.reason == TaReason::OffMap) p.z = path[i].z();
    out.push_back(p);
  }
  return out;
}

}  // namespace

PlanResult plan(std::shared_ptr<const TerrainMap> map, const PlanRequest& req, const std::atomic<bool>* cancel) {
  PlanControl control;
  control.cancel = cancel;
  return plan(std::move(map), req, control);
}

PlanResult plan(std::shared_ptr<const TerrainMap> map, const PlanRequest& req, const PlanControl& control) {
  const auto t0 = std::chrono::steady_clock::now();
  req.params.validate();
  req.options.validate();
  for (const auto* e : {&req.start, &req.goal}) {
    const char* which = e == &req.start ? "start" : "goal";
    if (!std::isfinite(e->x) || !std::isfinite(e->y)) throw InputError(which, "x and y must be finite numbers");
    if (e->z && !std::isfinite(*e->z)) throw InputError(std::string(which) + ".z", "must be a finite number");
    if (e->yaw && !std::isfinite(*e->yaw)) throw InputError(std::string(which) + ".yaw", "must be a finite number");
  }
  TerrainAssessor ta(std::move(map), req.vehicle);  // validates the vehicle and the map's density
  std::optional<StopCondition::Clock::time_point> deadline = control.deadline;
  if (req.options.time_budget_s > 0) {
    const auto budget = StopCondition::Clock::now() + std::chrono::duration_cast<StopCondition::Clock::duration>(
                                                          std::chrono::duration<double>(req.options.time_budget_s));
    deadline = deadline ? std::min(*deadline, budget) : budget;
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

  // The endpoints: on the surface (the requested level, or the top one), traversable.
  const double straight_yaw = std::atan2(req.goal.y - req.start.y, req.goal.x - req.start.x);
  Eigen::Vector3d ends[2];
  for (int e = 0; e < 2; ++e) {
    const PlanEndpoint& ep = e == 0 ? req.start : req.goal;
    const double band = req.vehicle.patch_band;
    std::optional<double> z;
    if (ep.z) {
      if (auto hit = ta.map().caster().surface_below(ep.x, ep.y, *ep.z + band, 2 * band)) z = *hit;
    } else {
      z = ta.map().surface_z(ep.x, ep.y);
    }
    if (!ta.map().bounds().contains_xy(ep.x, ep.y)) {
      res.message = std::string(e == 0 ? "start" : "goal") + " is outside the map's extent";
      return finish(e == 0 ? PlanOutcome::StartOffMap : PlanOutcome::GoalOffMap);
    }
    if (!z) {
      res.message = std::string(e == 0 ? "start" : "goal") + " is untraversable: hole (no surface under it)";
      return finish(e == 0 ? PlanOutcome::StartUntraversable : PlanOutcome::GoalUntraversable);
    }
    const Assessment a = ta.assess_at(ep.x, ep.y, *z, ep.yaw.value_or(straight_yaw));
    (e == 0 ? res.start_assessment : res.goal_assessment) = a;
    if (!a.traversable) {
      res.message = std::string(e == 0 ? "start" : "goal") + " is untraversable: " + ta_reason_name(a.reason);
      return finish(e == 0 ? PlanOutcome::StartUntraversable : PlanOutcome::GoalUntraversable);
    }
    ends[e] = {ep.x, ep.y, *z};
  }

  const auto stopped_outcome = [&] { return stop.cancelled() ? PlanOutcome::Cancelled : PlanOutcome::TimedOut; };
  const auto starting = [&](const char* phase) {
    if (control.on_progress) control.on_progress(PlanProgress{phase, false, {}});
  };
  const auto record = [&](const PhaseOutput& p) {
    res.phases.push_back(p.stats);
    if (control.on_progress) control.on_progress(PlanProgress{p.stats.name, true, p.stats});
    if (!p.path.empty()) {
      latest = p.path;
      res.path_length = p.stats.path_length;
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
  return finish(PlanOutcome::Success);
}

int first_invalid_segment(const TerrainAssessor& ta, const std::vector<Pose>& path, double edge_spacing) {
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    // Start each segment on the surface under the waypoint (the pose z is the fitted plane's).
    const double band = ta.vehicle().patch_band;
    auto z = ta.map().caster().surface_below(path[i].x, path[i].y, path[i].z + band, 2 * band);
    if (!z) return static_cast<int>(i);
    Pose a = path[i];
    a.z = *z;
    if (!ta.check_edge(a, path[i + 1].x, path[i + 1].y, edge_spacing).ok) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace muons
