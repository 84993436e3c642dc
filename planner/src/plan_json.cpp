#include "muons/plan_json.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace muons {
namespace {

std::string quote(const std::string& s) { return "\"" + json_escape(s) + "\""; }

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string pose_json(const Pose& p) {
  return "{\"x\": " + num(p.x) + ", \"y\": " + num(p.y) + ", \"z\": " + num(p.z) + ", \"roll\": " + num(p.roll) +
         ", \"pitch\": " + num(p.pitch) + ", \"yaw\": " + num(p.yaw) + "}";
}

std::string endpoint_json(const PlanEndpoint& e) {
  std::string s = "{\"x\": " + num(e.x) + ", \"y\": " + num(e.y);
  if (e.z) s += ", \"z\": " + num(*e.z);
  if (e.yaw) s += ", \"yaw\": " + num(*e.yaw);
  return s + "}";
}

}  // namespace

std::string json_escape(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') out += '\\', out += static_cast<char>(c);
    else if (c == '\n') out += "\\n";
    else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else out += static_cast<char>(c);
  }
  return out;
}

std::string plan_result_json(const PlanResult& r, const PlanRequest& q, const std::string& params_name) {
  std::ostringstream o;
  const PlannerParameters& p = q.params;
  o << "{\n  \"outcome\": " << quote(plan_outcome_name(r.outcome)) << ",\n  \"message\": " << quote(r.message)
    << ",\n  \"seed\": " << q.seed << ",\n  \"check_edges\": " << (q.options.check_edges ? "true" : "false")
    << ",\n  \"parameters\": {\"name\": " << quote(params_name) << ", \"r_exp_birrt\": " << num(p.r_exp_birrt)
    << ", \"k\": " << num(p.k) << ", \"r_exp_rrtstar\": " << num(p.r_exp_rrtstar) << ", \"alpha\": " << num(p.alpha)
    << ", \"n_max_avg\": " << num(p.n_max_avg) << ", \"delta_max\": " << num(p.delta_max)
    << ", \"delta_min\": " << num(p.delta_min) << "},\n  \"start\": " << endpoint_json(q.start)
    << ",\n  \"goal\": " << endpoint_json(q.goal) << ",\n  \"path_length_m\": " << num(r.path_length)
    << ",\n  \"time_ms\": " << num(r.time_ms) << ",\n  \"ta_evaluations\": " << r.ta_evaluations
    << ",\n  \"phases\": [";
  for (std::size_t i = 0; i < r.phases.size(); ++i) {
    const PhaseStats& s = r.phases[i];
    o << (i ? ",\n" : "\n") << "    {\"name\": " << quote(s.name) << ", \"time_ms\": " << num(s.time_ms)
      << ", \"iterations\": " << s.iterations << ", \"vertices\": " << s.vertices
      << ", \"path_length_m\": " << num(s.path_length) << ", \"ta_evaluations\": " << s.ta_evaluations
      << ", \"exit\": " << quote(s.exit) << "}";
  }
  o << (r.phases.empty() ? "]" : "\n  ]") << ",\n  \"waypoints\": [";
  for (std::size_t i = 0; i < r.waypoints.size(); ++i) o << (i ? ",\n" : "\n") << "    " << pose_json(r.waypoints[i]);
  o << (r.waypoints.empty() ? "]" : "\n  ]");
  const auto assessment = [&](const char* name, const std::optional<Assessment>& a) {
    if (!a) return;
    o << ",\n  \"" << name << "\": {\"traversable\": " << (a->traversable ? "true" : "false")
      << ", \"reason\": " << quote(ta_reason_name(a->reason)) << ", \"roughness\": " << num(a->roughness)
      << ", \"points\": " << a->points << ", \"pose\": " << pose_json(a->pose) << "}";
  };
  o << ",\n  \"goal_tolerance_m\": " << num(q.goal_tolerance)
    << ",\n  \"allow_untraversable_start\": " << (q.allow_untraversable_start ? "true" : "false")
    << ",\n  \"start_forgiven\": " << (r.start_forgiven ? "true" : "false");
  assessment("start_assessment", r.start_assessment);
  assessment("goal_assessment", r.goal_assessment);
  if (r.goal_substitute) o << ",\n  \"goal_substitute\": " << pose_json(*r.goal_substitute);
  if (r.nearest_passing) o << ",\n  \"nearest_passing\": " << pose_json(*r.nearest_passing);
  if (r.path_terrain) {
    const PathTerrain& t = *r.path_terrain;
    o << ",\n  \"path_terrain\": {\"samples\": " << t.samples << ", \"failing_edges\": " << t.failing_edges
      << ", \"mean_ta_cost\": " << num(t.mean_ta_cost) << ", \"max_ta_cost\": " << num(t.max_ta_cost);
    o << ", \"hardest\": {\"roughness\": " << num(t.hardest.roughness) << ", \"pose\": " << pose_json(t.hardest.pose)
      << "}}";
  }
  if (r.frontier) {
    const SearchFrontier& f = *r.frontier;
    o << ",\n  \"frontier\": {\"nearest_to_goal\": " << pose_json(f.nearest_to_goal)
      << ", \"distance_to_goal_m\": " << num(f.distance_to_goal) << ", \"nearest_to_start\": " << pose_json(f.nearest_to_start)
      << ", \"distance_to_start_m\": " << num(f.distance_to_start) << ", \"gap_m\": " << num(f.gap)
      << ", \"start_tree_vertices\": " << f.start_tree_vertices << ", \"goal_tree_vertices\": " << f.goal_tree_vertices
      << ", \"blocked_by\": {";
    for (std::size_t i = 0; i < f.blocked_by.size(); ++i)
      o << (i ? ", " : "") << quote(f.blocked_by[i].first) << ": " << f.blocked_by[i].second;
    o << "}}";
  }
  o << "\n}\n";
  return o.str();
}

}  // namespace muons
