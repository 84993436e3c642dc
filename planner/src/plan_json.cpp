#include "muons/plan_json.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "json_value.hpp"
#include "muons/error.hpp"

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
    << ",\n  \"start_forgiven\": " << (r.start_forgiven ? "true" : "false")
    << ",\n  \"at_capability\": " << (r.at_capability ? "true" : "false");
  assessment("start_assessment", r.start_assessment);
  assessment("goal_assessment", r.goal_assessment);
  if (r.goal_substitute) o << ",\n  \"goal_substitute\": " << pose_json(*r.goal_substitute);
  if (r.nearest_passing) o << ",\n  \"nearest_passing\": " << pose_json(*r.nearest_passing);
  if (r.path_terrain) o << ",\n  \"path_terrain\": " << path_terrain_json(*r.path_terrain);
  if (r.frontier) {
    const SearchFrontier& f = *r.frontier;
    o << ",\n  \"frontier\": {\"nearest_to_goal\": " << pose_json(f.nearest_to_goal)
      << ", \"distance_to_goal_m\": " << num(f.distance_to_goal) << ", \"nearest_to_start\": " << pose_json(f.nearest_to_start)
      << ", \"distance_to_start_m\": " << num(f.distance_to_start) << ", \"gap_m\": " << num(f.gap)
      << ", \"gap_start\": " << pose_json(f.gap_start) << ", \"gap_goal\": " << pose_json(f.gap_goal)
      << ", \"start_tree_vertices\": " << f.start_tree_vertices << ", \"goal_tree_vertices\": " << f.goal_tree_vertices
      << ", \"blocked_by\": {";
    for (std::size_t i = 0; i < f.blocked_by.size(); ++i)
      o << (i ? ", " : "") << quote(f.blocked_by[i].first) << ": " << f.blocked_by[i].second;
    o << "}}";
  }
  o << "\n}\n";
  return o.str();
}

std::string path_terrain_json(const PathTerrain& t) {
  std::string s = "{\"samples\": " + std::to_string(t.samples) + ", \"failing_edges\": " + std::to_string(t.failing_edges) +
                  ", \"mean_ta_cost\": " + num(t.mean_ta_cost) + ", \"max_ta_cost\": " + num(t.max_ta_cost);
  if (t.samples > 0)
    s += ", \"hardest\": {\"roughness\": " + num(t.hardest.roughness) + ", \"pose\": " + pose_json(t.hardest.pose) + "}";
  if (t.failing_edges > 0) {
    s += ", \"failing_by\": {";
    for (std::size_t i = 0; i < t.failing_by.size(); ++i)
      s += (i ? ", " : "") + quote(t.failing_by[i].first) + ": " + std::to_string(t.failing_by[i].second);
    s += "}, \"failing_beside\": " + std::to_string(t.failing_beside);
  }
  return s + "}";
}

namespace {

// Reads paths from one JSON value; `first_line` is the file line the value's line 1 is on.
struct PathReader {
  const std::string& source;
  int first_line = 1;

  [[noreturn]] void bad(const json::Value& v, const std::string& what) const {
    throw InputError(source, "line " + std::to_string(v.line + first_line - 1) + ": " + what);
  }

  double coordinate(const json::Value& v) const {
    if (v.kind != json::Value::Kind::Number || !std::isfinite(v.number)) bad(v, "a coordinate must be a finite number");
    return v.number;
  }

  Pose waypoint(const json::Value& v) const {
    Pose p;
    p.z = std::nan("");
    if (v.kind == json::Value::Kind::Array) {
      if (v.array.size() < 2 || v.array.size() > 3) bad(v, "a waypoint array is [x, y] or [x, y, z]");
      p.x = coordinate(v.array[0]);
      p.y = coordinate(v.array[1]);
      if (v.array.size() == 3) p.z = coordinate(v.array[2]);
      return p;
    }
    if (v.kind != json::Value::Kind::Object) bad(v, "a waypoint is [x, y], [x, y, z] or {\"x\": ..., \"y\": ...}");
    bool has_x = false, has_y = false;
    for (const auto& [key, value] : v.object) {
      if (key == "x") p.x = coordinate(value), has_x = true;
      else if (key == "y") p.y = coordinate(value), has_y = true;
      else if (key == "z") p.z = coordinate(value);
    }
    if (!has_x || !has_y) bad(v, "a waypoint object needs \"x\" and \"y\"");
    return p;
  }

  NamedPath path(const json::Value& v, const std::string& fallback_name) const {
    NamedPath out{fallback_name, {}};
    const json::Value* points = nullptr;
    if (v.kind == json::Value::Kind::Array) points = &v;
    else if (v.kind == json::Value::Kind::Object) {
      for (const auto& [key, value] : v.object) {
        if (key == "waypoints") points = &value;
        else if (key == "key" || key == "name") {
          if (value.kind != json::Value::Kind::String) bad(value, "\"" + key + "\" must be a string");
          out.name = value.string;
        }
      }
      if (!points) bad(v, "a path object needs \"waypoints\"");
    } else {
      bad(v, "a path is an array of waypoints or an object with \"waypoints\"");
    }
    if (points->kind != json::Value::Kind::Array) bad(*points, "\"waypoints\" must be an array");
    for (const json::Value& w : points->array) out.waypoints.push_back(waypoint(w));
    return out;
  }
};

}  // namespace

std::vector<NamedPath> read_paths_json(const std::string& text, const std::string& source) {
  std::vector<NamedPath> out;
  // JSON lines (one path per line) when the text holds more than one value, else one value.
  std::vector<std::pair<std::string, int>> lines;
  std::istringstream in(text);
  std::string line;
  int n = 0, non_empty = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.emplace_back(line, n), ++non_empty;
  }
  bool json_lines = non_empty > 1;
  if (json_lines) {  // a pretty-printed single value spans lines too: then its first line alone is no value
    try {
      json::parse(lines.front().first, source);
    } catch (const InputError&) {
      json_lines = false;
    }
  }
  if (!json_lines) {
    out.push_back(PathReader{source}.path(json::parse(text, source), "path 1"));
    return out;
  }
  for (const auto& [l, number] : lines) {
    json::Value v;
    try {
      v = json::parse(l, source);
    } catch (const InputError& e) {
      throw InputError(source, "line " + std::to_string(number) + ": not a JSON path (" + e.what() + ")");
    }
    out.push_back(PathReader{source, number}.path(v, "path " + std::to_string(out.size() + 1)));
  }
  return out;
}

}  // namespace muons
