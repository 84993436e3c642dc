#include "muons/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include "muons/error.hpp"
#include "endpoints.hpp"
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
  validate_focus_iterations(birrt_focus_iterations, "options.birrt_focus_iterations");
  if (rrtstar_max_iterations < 0) throw InputError("options.rrtstar_max_iterations", "must be >= 0");
  if (lto_max_iterations < 0) throw InputError("options.lto_max_iterations", "must be >= 0");
  if (!std::isfinite(lto_shrink) || lto_shrink <= 0 || lto_shrink >= 1)
    throw InputError("options.lto_shrink", "must be in (0, 1)");
  if (!std::isfinite(w_curvature) || w_curvature < 0) throw InputError("options.w_curvature", "must be >= 0");
  if (!std::isfinite(w_traversability) || w_traversability < 0)
    throw InputError("options.w_traversability", "must be >= 0");
  validate_time_budget(time_budget_s, "options.time_budget_s");
  validate_refine_time(refine_time_s, "options.refine_time_s");
  validate_refine_evaluations(refine_evaluations, "options.refine_evaluations");
  validate_turn_weight(w_turn, "options.w_turn");
  validate_terrain_weight(w_terrain, "options.w_terrain");
}

int PlanOptions::birrt_cap(const Bounds& map, const VehicleModel& vehicle) const {
  if (!birrt_scale_with_map) return birrt_max_iterations;
  const VehicleModel husky;
  const double area = static_cast<double>(map.max.x() - map.min.x()) * static_cast<double>(map.max.y() - map.min.y());
  const double footprints = area / (vehicle.length * vehicle.width);
  const double reference = 100.0 * 100.0 / (husky.length * husky.width);
  if (!(footprints > reference)) return birrt_max_iterations;  // small maps (and NaN) keep the cap
  return static_cast<int>(std::min<double>(kMaxBirrtIterations, std::round(birrt_max_iterations * (footprints / reference))));
}

void PlanOptions::validate_terrain_weight(double w, const std::string& field) {
  if (!std::isfinite(w) || w < 0 || w > kMaxTerrainWeight)
    throw InputError(field, "must be a finite number in [0, " + std::to_string(static_cast<int>(kMaxTerrainWeight)) +
                                "] (a metre costs 1 + w x its TA cost)");
}

void PlanOptions::validate_turn_weight(double w, const std::string& field) {
  if (!std::isfinite(w) || w < 0 || w > kMaxTurnWeight)
    throw InputError(field, "must be a finite number in [0, " + std::to_string(static_cast<int>(kMaxTurnWeight)) + "] (m per rad)");
}

void PlanOptions::validate_refine_time(double seconds, const std::string& field) {
  if (!std::isfinite(seconds) || seconds < 0 || seconds > kMaxRefineTimeS)
    throw InputError(field, "must be a finite number in [0, " + std::to_string(static_cast<int>(kMaxRefineTimeS)) + "] (s)");
}

void PlanOptions::validate_time_budget(double seconds, const std::string& field) {
  if (!std::isfinite(seconds) || seconds < 0 || seconds > kMaxTimeBudgetS)
    throw InputError(field, "must be a finite number in [0, " + std::to_string(static_cast<int>(kMaxTimeBudgetS)) + "] (s; 0: none)");
}

void PlanOptions::validate_focus_iterations(int64_t n, const std::string& field) {
  if (n < 0 || n > kMaxBirrtIterations)
    throw InputError(field, "must be in [0, " + std::to_string(kMaxBirrtIterations) + "] (Bi-RRT iterations; 0: no focus)");
}

void PlanOptions::validate_refine_evaluations(int64_t n, const std::string& field) {
  if (n < 0 || n > kMaxRefineEvaluations)
    throw InputError(field, "must be in [0, " + std::to_string(kMaxRefineEvaluations) + "] (TA evaluations)");
}

double path_length(const Path3& path) {
  double len = 0;
  for (std::size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).norm();
  return len;
}

namespace {

// Each reason's count, most frequent first (ties in the reasons' order): what a frontier's
// steps or a path's edges were blocked by.
template <typename Count>
std::vector<std::pair<std::string, Count>> by_count(const std::map<TaReason, Count>& counts) {
  std::vector<std::pair<std::string, Count>> out;
  for (const auto& [reason, n] : counts) out.emplace_back(reason.name(), n);
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  return out;
}

// PlanResult::path_terrain of `path` (local coordinates; a NaN z: no surface there).
PathTerrain assess_path3(const TerrainAssessor& ta, const Path3& path, double spacing) {
  PathTerrain out;
  std::map<TaReason, int> failing;
  double sum = 0;
  const auto take = [&](const Assessment& s) {
    const double c = ta.ta_cost(s);
    sum += c;
    if (out.samples++ == 0 || c > out.max_ta_cost) out.max_ta_cost = c, out.hardest = s;
  };
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector3d &a = path[i - 1], &b = path[i];
    if ((b - a).head<2>().norm() < 1e-9) continue;
    if (std::isnan(a.z())) {
      ++out.failing_edges;
      ++failing[TaReason::Hole];
      continue;
    }
    const double yaw = std::atan2(b.y() - a.y(), b.x() - a.x());
    const TerrainAssessor::Walk w = ta.walk_edge(Pose{a.x(), a.y(), a.z(), 0, 0, yaw}, b.x(), b.y(), spacing, yaw,
                                                 out.samples == 0 ? 0 : 1,
                                                 [&](int, double, const Assessment& s) { take(s); });
    if (w.failure) {
      ++out.failing_edges;
      ++failing[w.failure->reason];
      if (w.failure->beside) ++out.failing_beside;
    }
  }
  out.failing_by = by_count(failing);
  out.mean_ta_cost = out.samples > 0 ? sum / out.samples : 0.0;
  return out;
}

}  // namespace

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
  if (!hit) {
    if (blocked) ++(*blocked)[TaReason::Hole];
    return std::nullopt;
  }
  const Eigen::Vector3d v(n.x(), n.y(), *hit);
  if (!request.options.check_edges) {  // the paper's behaviour: the new vertex alone, heading as driven
    const double yaw = forward ? std::atan2(n.y() - q.y(), n.x() - q.x()) : std::atan2(q.y() - n.y(), q.x() - n.x());
    const Assessment a = ta.assess_at(n.x(), n.y(), v.z(), yaw);
    if (!a.traversable) {
      if (blocked) ++(*blocked)[a.reason];
      return std::nullopt;
    }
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
  std::vector<double> z{q.z()};  // surface height of every sample that passed
  const TerrainAssessor::Walk walk = ta.walk_edge(Pose{q.x(), q.y(), q.z(), 0, 0, yaw}, n.x(), n.y(),
                                                  request.options.edge_spacing, yaw, 1,
                                                  [&](int, double h, const Assessment&) { z.push_back(h); });
  const int steps = walk.steps;
  const double step = len / steps;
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

bool PhaseContext::edge_ok(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* ta_cost) const {
  const PlanOptions& o = request.options;
  if ((b - a).head<2>().norm() < 1e-9) {
    if (ta_cost) *ta_cost = 0;
    return ta.same_level(a.z(), b.z());
  }
  // Both modes follow the surface from a and must arrive on b's level; the paper's mode
  // assesses only b, ours every edge_spacing m.
  const EdgeCheck e = ta.check_edge(Pose{a.x(), a.y(), a.z(), 0, 0, 0}, b.x(), b.y(), o.edge_spacing, o.check_edges, b.z());
  if (!e.ok && blocked) ++(*blocked)[e.failure.reason];
  if (ta_cost) *ta_cost = e.ta_cost;
  return e.ok;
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

// "; the start's tree came within 4.20 m of the goal, ... of each other (at x, y); blocked by rough 812, hole 311"
std::string frontier_summary(const SearchFrontier& f) {
  char buf[240];
  std::snprintf(buf, sizeof buf, "; the start's tree came within %.2f m of the goal (at %.2f, %.2f), the trees within %.2f m of each other (at %.2f, %.2f)",
                f.distance_to_goal, f.nearest_to_goal.x, f.nearest_to_goal.y, f.gap, 0.5 * (f.gap_start.x + f.gap_goal.x),
                0.5 * (f.gap_start.y + f.gap_goal.y));
  std::string out = buf;
  for (std::size_t i = 0; i < f.blocked_by.size() && i < 4; ++i)
    out += (i ? ", " : "; blocked by ") + f.blocked_by[i].first + " " + std::to_string(f.blocked_by[i].second);
  return out;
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

// One search in the map's local frame (the points' own coordinates; see TerrainMap::origin).
PlanResult search_once(std::shared_ptr<const TerrainMap> map, const PlanRequest& req, const PlanControl& control) {
  const auto t0 = std::chrono::steady_clock::now();
  req.params.validate();
  req.options.validate();
  validate_endpoints(req);
  // Validates the vehicle and the map's density.
  TerrainAssessor ta(std::move(map), req.vehicle, req.criteria ? *req.criteria : standard_ta_criteria());
  ta.keep_out(req.keep_out);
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
  bool ends_near_goal = false;  // Bi-RRT ended at its start tree's vertex near the goal
  const auto finish = [&](PlanOutcome outcome) -> PlanResult& {
    res.outcome = outcome;
    res.ta_evaluations = ta.evaluations();
    if (!latest.empty()) {
      res.waypoints = to_poses(ta, latest, req.goal.yaw);
      res.path_terrain = assess_path3(ta, latest, req.options.edge_spacing);
      if (ends_near_goal) res.goal_substitute = res.waypoints.back();
    }
    res.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return res;
  };

  Eigen::Vector3d ends[2];
  if (const std::optional<PlanOutcome> refused = resolve_endpoints(ta, req, res, ends)) return finish(*refused);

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
  std::map<TaReason, long> blocked;
  PhaseContext search = ctx;
  search.blocked = &blocked;
  PhaseOutput bi = run_bi_rrt(search, ends[0], ends[1]);
  record(bi);
  if (bi.frontier) {
    bi.frontier->blocked_by = by_count(blocked);
    if (bi.path.empty()) res.frontier = bi.frontier;
  }
  if (bi.stats.exit == "near_goal") {  // the trees never met; the start's came within goal_tolerance
    ends_near_goal = true;
    char buf[256];
    std::snprintf(buf, sizeof buf, "bi-rrt's trees did not meet within %d iterations: the path ends at the start tree's vertex nearest the goal, within goal_tolerance %.2f m",
                  req.options.birrt_cap(ta.map().bounds(), req.vehicle), req.goal_tolerance);
    res.message += (res.message.empty() ? "" : "; ") + std::string(buf) + (bi.frontier ? frontier_summary(*bi.frontier) : "");
  }
  if (bi.end == PhaseEnd::Stopped) {
    res.message = "stopped during bi-rrt" + frontier_summary(*res.frontier);
    return finish(stopped_outcome());
  }
  if (bi.end == PhaseEnd::Failed) {
    const int focus = req.options.birrt_focus_iterations;
    res.message = "bi-rrt found no path within " + std::to_string(req.options.birrt_cap(ta.map().bounds(), req.vehicle)) +
                  " iterations" + (focus > 0 ? " and " + std::to_string(focus) + " more focused where its trees came nearest" : "") +
                  frontier_summary(*res.frontier);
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
  const bool work_bounded = req.options.refine_evaluations > 0;
  if ((refine_until || work_bounded) && req.options.check_edges) {
    if (control.deadline)
      refine_until = std::min(refine_until.value_or(*control.deadline), *control.deadline - kReplyMargin);
    StopCondition refine_stop(refine_until, control.cancel, control.is_cancelled);
    if (work_bounded) {
      const uint64_t until = ta.evaluations() + static_cast<uint64_t>(req.options.refine_evaluations);
      refine_stop = refine_stop.with_work_limit([&ta] { return ta.evaluations(); }, until);
    }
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

// The search within the vehicle's limits, then, if it ended NoPath and the request gives the
// vehicle's capability, one more at the capability in what is left of the time budget.
PlanResult plan_local(const std::shared_ptr<const TerrainMap>& map, const PlanRequest& req, const PlanControl& control) {
  if (req.capability) {
    req.vehicle.validate();  // a bad vehicle field is the vehicle's, not the capability's
    req.capability->validate(req.vehicle, "capability");
  }
  const auto t0 = std::chrono::steady_clock::now();
  PlanResult first = search_once(map, req, control);
  if (first.outcome != PlanOutcome::NoPath || !req.capability) return first;
  if (control.deadline && StopCondition::Clock::now() >= *control.deadline) return first;  // no time left for it
  if (*req.capability == CapabilityLimits::of(req.vehicle)) return first;  // nothing looser to search at
  PlanRequest again = req;
  again.vehicle = req.capability->applied_to(req.vehicle);
  again.capability.reset();
  if (req.options.time_budget_s > 0) {
    const double left = req.options.time_budget_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (left <= 0) return first;
    again.options.time_budget_s = left;
  }
  PlanResult res = search_once(map, again, control);
  res.at_capability = true;
  res.message = "no path within the vehicle's limits (" + first.message + "); searched again at its capability" +
                (res.message.empty() ? "" : ": " + res.message);
  res.time_ms += first.time_ms;
  res.ta_evaluations += first.ta_evaluations;
  return res;
}

void shift(Pose& p, const Eigen::Vector3d& by) {
  p.x += by.x();
  p.y += by.y();
  p.z += by.z();
}

}  // namespace

PlanResult plan(std::shared_ptr<const TerrainMap> map, const PlanRequest& req, const PlanControl& control) {
  // In the caller's coordinates, so a message names the zone and endpoint as it sent them.
  validate_keep_out(req.keep_out, req.start.x, req.start.y, req.goal.x, req.goal.y);
  const Eigen::Vector3d origin = map->origin();
  if (origin.isZero()) return plan_local(std::move(map), req, control);
  // The request and the result are in the map file's frame; the planner works in the map's.
  PlanRequest local = req;
  for (PlanEndpoint* e : {&local.start, &local.goal}) {
    e->x -= origin.x();
    e->y -= origin.y();
    if (e->z) *e->z -= origin.z();
  }
  for (KeepOutZone& z : local.keep_out) {
    z.x -= origin.x();
    z.y -= origin.y();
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
  if (res.nearest_passing) shift(*res.nearest_passing, origin);
  if (res.frontier) {
    shift(res.frontier->nearest_to_goal, origin);
    shift(res.frontier->nearest_to_start, origin);
  }
  if (res.start_assessment) shift(res.start_assessment->pose, origin);
  if (res.goal_assessment) shift(res.goal_assessment->pose, origin);
  if (res.path_terrain) shift(res.path_terrain->hardest.pose, origin);
  return res;
}

PathTerrain assess_path(const TerrainAssessor& ta, const std::vector<Pose>& path, double edge_spacing) {
  if (!std::isfinite(edge_spacing) || edge_spacing <= 0)
    throw InputError("edge_spacing", "must be a finite number > 0 (m)");
  double length = 0;
  for (std::size_t i = 1; i < path.size(); ++i) length += std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
  constexpr double kMaxSamples = 1e7;  // beyond, a mistake (a path across a continent at 1 mm), not a check
  if (!std::isfinite(length) || length / edge_spacing > kMaxSamples)
    throw InputError("path", "too long for edge_spacing " + std::to_string(edge_spacing) + " m: at most " +
                                 std::to_string(static_cast<long>(kMaxSamples)) + " samples");
  const Eigen::Vector3d& origin = ta.map().origin();
  Path3 local;
  for (const Pose& p : path) {
    const double x = p.x - origin.x(), y = p.y - origin.y();
    const std::optional<double> z = std::isnan(p.z) ? ta.surface_under(x, y) : ta.surface_near(x, y, p.z - origin.z());
    local.emplace_back(x, y, z.value_or(std::nan("")));
  }
  PathTerrain out = assess_path3(ta, local, edge_spacing);
  shift(out.hardest.pose, origin);
  return out;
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
