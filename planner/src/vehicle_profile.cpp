#include "muons/vehicle_profile.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "json_value.hpp"
#include "muons/error.hpp"
#include "muons/plan_json.hpp"
#include "muons/planner.hpp"

namespace muons {
namespace {

constexpr double kDeg = M_PI / 180;

// The simulated Husky's capability (`muons-sim capability`, docs/SIMULATION.md: DART, the
// ODE detector, 1 mm steps): the largest step it climbs from rest, the largest block between
// its tracks its belly clears, the steepest climb, descent and side slope it holds.
constexpr double kHuskyStepFromRest = 0.165625, kHuskyBellyBump = 0.159375;
constexpr double kHuskyClimbDeg = 45.1350358574702, kHuskyDescentDeg = 46.728552369033736,
                 kHuskySideSlopeDeg = 44.844193107167087;
// The share of each figure the profile allows, chosen on the generalization study's train
// missions (docs/campaigns/generalization: 0.9 beside 0.8, SR 0.933 against 0.893).
constexpr double kHuskyMargin = 0.9;

VehicleProfile husky_paper() {
  VehicleProfile p;
  p.name = "husky-paper";
  p.description = "Clearpath Husky A200 with the paper's fixed limits and the paper's planner";
  return p;  // VehicleModel's and ProfilePlanner's defaults are the paper's
}

// The planner settings the study measured best on its train missions (docs/VEHICLES.md,
// docs/campaigns/generalization/screen): every profile an operator writes gets them unless it
// says otherwise. The refinement's 100,000 TA evaluations (about half a second idle) give
// SR 0.915-0.922 on the train screens where 200,000 (twice the time) give 0.922-0.933 and
// 25,000 fall to 0.896: half the time for about 0.01 of SR (docs/VEHICLES.md). Its terrain
// cost: 1 gave 0.937 against 0.917 on 540 train trials (stuck 34 -> 20); 3 with the study's
// shifted-start dry runs 0.954 on the old classes and 0.956 against 0.944 on the recalibrated
// ones (540 paired train trials each), the configuration the test run of record measures.
ProfilePlanner measured_planner() {
  ProfilePlanner p;
  p.partial_extensions = true;
  p.birrt_max_iterations = 200000;
  p.birrt_scale_with_map = true;
  p.birrt_focus_iterations = 20000;
  p.refine_evaluations = 100000;
  p.w_terrain = 3.0;
  p.allow_untraversable_start = true;
  p.goal_tolerance = 1.0;
  return p;
}

// The simulated Husky's measured limits times `margin`. As sim/src/capability.cpp's
// measured_vehicle (tested equal): no angle looser than the paper's, since the angles were
// measured on pure slopes of perfect grip.
CapabilityLimits husky_limits(double margin) {
  const VehicleModel paper;
  CapabilityLimits l;
  l.roughness_limit = margin * std::min(kHuskyStepFromRest, kHuskyBellyBump);
  l.pitch_min = std::max(paper.pitch_min, -margin * kHuskyClimbDeg * kDeg);
  l.pitch_max = std::min(paper.pitch_max, margin * kHuskyDescentDeg * kDeg);
  l.roll_limit = std::min(paper.roll_limit, margin * kHuskySideSlopeDeg * kDeg);
  l.ground_clearance = margin * kHuskyBellyBump;
  return l;
}

VehicleProfile husky() {
  VehicleProfile p;
  p.name = "husky";
  p.description = "Clearpath Husky A200, the simulated Husky's measured capability (x 0.9) and the measured planner";
  p.vehicle = husky_limits(kHuskyMargin).applied_to(VehicleModel{});
  // With no way within the margin, a search at the measured figures themselves: on the train
  // missions where the margin left none (screen/capability.md).
  p.capability = husky_limits(1.0);
  p.planner = measured_planner();
  return p;
}

std::string snake_case(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (std::isupper(static_cast<unsigned char>(c))) {
      out += '_';
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else {
      out += c;
    }
  }
  return out;
}

// Reads one object's fields into typed slots, refusing unknown keys and wrong kinds.
class Fields {
 public:
  Fields(const json::Value& object, std::string prefix, const std::string& source)
      : object_(object), prefix_(std::move(prefix)), source_(source) {
    if (object.kind != json::Value::Kind::Object) fail(prefix_.empty() ? "profile" : prefix_.substr(0, prefix_.size() - 1), object, "must be an object");
  }
  void number(const char* key, double& out) {
    if (const json::Value* v = find(key)) {
      if (v->kind != json::Value::Kind::Number) fail(key, *v, std::string("must be a number, got ") + v->kind_name());
      out = v->number;
    }
  }
  template <class Int>
  void integer(const char* key, Int& out) {
    double d = static_cast<double>(out);
    number(key, d);
    if (d != std::floor(d) || std::abs(d) > 9e15) fail(key, *find(key), "must be a whole number");
    // Out of the field's range: refused here, before a conversion that would wrap it.
    if (d < static_cast<double>(std::numeric_limits<Int>::min()) || d > static_cast<double>(std::numeric_limits<Int>::max()))
      fail(key, *find(key), "is out of range");
    out = static_cast<Int>(d);
  }
  void boolean(const char* key, bool& out) {
    if (const json::Value* v = find(key)) {
      if (v->kind != json::Value::Kind::Bool) fail(key, *v, std::string("must be true or false, got ") + v->kind_name());
      out = v->boolean;
    }
  }
  void string(const char* key, std::string& out) {
    if (const json::Value* v = find(key)) {
      if (v->kind != json::Value::Kind::String) fail(key, *v, std::string("must be a string, got ") + v->kind_name());
      out = v->string;
    }
  }
  const json::Value* find(const char* key) {
    for (std::size_t i = 0; i < object_.object.size(); ++i)
      if (snake_case(object_.object[i].first) == key) {
        used_.push_back(i);
        return &object_.object[i].second;
      }
    return nullptr;
  }
  // After every known key was read: anything left is a typo or a field of another version.
  void no_others(const std::string& known) const {
    for (std::size_t i = 0; i < object_.object.size(); ++i)
      if (std::find(used_.begin(), used_.end(), i) == used_.end())
        fail(object_.object[i].first.c_str(), object_.object[i].second, "is not a profile field (known: " + known + ")");
  }

 private:
  [[noreturn]] void fail(const std::string& key, const json::Value& at, const std::string& what) const {
    throw InputError(source_ + ": " + prefix_ + key, "line " + std::to_string(at.line) + ": " + what);
  }
  const json::Value& object_;
  std::string prefix_;
  const std::string& source_;
  std::vector<std::size_t> used_;
};

// One table of the fields a profile's "vehicle" and a request's VehicleLimits name.
struct NamedField {
  const char* name;
  double VehicleModel::*member;
};
constexpr NamedField kVehicleFields[] = {
    {"length", &VehicleModel::length},
    {"width", &VehicleModel::width},
    {"roll_limit", &VehicleModel::roll_limit},
    {"pitch_min", &VehicleModel::pitch_min},
    {"pitch_max", &VehicleModel::pitch_max},
    {"roughness_limit", &VehicleModel::roughness_limit},
    {"ground_clearance", &VehicleModel::ground_clearance},
    {"wheelbase", &VehicleModel::wheelbase},
    {"track", &VehicleModel::track},
    {"tyre_radius", &VehicleModel::tyre_radius},
    {"tyre_width", &VehicleModel::tyre_width},
    {"tracking_margin", &VehicleModel::tracking_margin},
    {"drift_margin", &VehicleModel::drift_margin},
    {"slide_per_roll", &VehicleModel::slide_per_roll},
    {"rough_climb_base", &VehicleModel::rough_climb_base},
    {"rough_climb_loss", &VehicleModel::rough_climb_loss},
    {"patch_band", &VehicleModel::patch_band},
    {"body_height", &VehicleModel::body_height},
    {"ta_cost_limit", &VehicleModel::ta_cost_limit},
};

// The limits a profile's "capability" names.
struct CapabilityField {
  const char* name;
  double CapabilityLimits::*member;
};
constexpr CapabilityField kCapabilityFields[] = {
    {"roll_limit", &CapabilityLimits::roll_limit},
    {"pitch_min", &CapabilityLimits::pitch_min},
    {"pitch_max", &CapabilityLimits::pitch_max},
    {"roughness_limit", &CapabilityLimits::roughness_limit},
    {"ground_clearance", &CapabilityLimits::ground_clearance},
};
std::string capability_field_names() {
  std::string out;
  for (const CapabilityField& f : kCapabilityFields) out += (out.empty() ? "" : ", ") + std::string(f.name);
  return out;
}

VehicleProfile profile_from(const json::Value& root, const std::string& source) {
  VehicleProfile p;  // the vehicle's defaults are the paper's Husky
  p.planner = measured_planner();
  Fields top(root, "", source);
  top.string("name", p.name);
  top.string("description", p.description);
  if (const json::Value* v = top.find("vehicle")) {
    Fields f(*v, "vehicle.", source);
    for (const NamedField& field : kVehicleFields) f.number(field.name, p.vehicle.*field.member);
    f.no_others(vehicle_field_names());
  }
  if (const json::Value* v = top.find("capability")) {
    Fields f(*v, "capability.", source);
    CapabilityLimits c = CapabilityLimits::of(p.vehicle);  // a limit left out is the vehicle's own
    for (const CapabilityField& field : kCapabilityFields) f.number(field.name, c.*field.member);
    f.no_others(capability_field_names());
    p.capability = c;
  }
  if (const json::Value* v = top.find("planner")) {
    Fields f(*v, "planner.", source);
    f.boolean("partial_extensions", p.planner.partial_extensions);
    f.integer("birrt_max_iterations", p.planner.birrt_max_iterations);
    f.boolean("birrt_scale_with_map", p.planner.birrt_scale_with_map);
    f.integer("birrt_focus_iterations", p.planner.birrt_focus_iterations);
    f.integer("refine_evaluations", p.planner.refine_evaluations);
    f.number("w_turn", p.planner.w_turn);
    f.number("w_terrain", p.planner.w_terrain);
    f.boolean("allow_untraversable_start", p.planner.allow_untraversable_start);
    f.number("goal_tolerance_m", p.planner.goal_tolerance);
    f.no_others(
        "partial_extensions, birrt_max_iterations, birrt_scale_with_map, birrt_focus_iterations, "
        "refine_evaluations, w_turn, w_terrain, allow_untraversable_start, goal_tolerance_m");
  }
  top.no_others("name, description, vehicle, capability, planner");
  if (p.name.empty()) throw InputError(source + ": name", "is required");
  try {
    p.validate();
  } catch (const InputError& e) {
    throw e.within(source + ": ");
  }
  return p;
}

}  // namespace

void ProfilePlanner::validate(const std::string& prefix) const {
  if (birrt_max_iterations < 1 || birrt_max_iterations > PlanOptions::kMaxBirrtIterations)
    throw InputError(prefix + "birrt_max_iterations",
                     "must be in [1, " + std::to_string(PlanOptions::kMaxBirrtIterations) + "]");
  PlanOptions::validate_focus_iterations(birrt_focus_iterations, prefix + "birrt_focus_iterations");
  PlanOptions::validate_refine_evaluations(refine_evaluations, prefix + "refine_evaluations");
  PlanOptions::validate_turn_weight(w_turn, prefix + "w_turn");
  PlanOptions::validate_terrain_weight(w_terrain, prefix + "w_terrain");
  if (!std::isfinite(goal_tolerance) || goal_tolerance < 0 || goal_tolerance > 100)
    throw InputError(prefix + "goal_tolerance_m", "must be a finite number in [0, 100] (m)");
}

void validate_profile_name(const std::string& name, const std::string& field) {
  if (name.empty() || name.size() > 64) throw InputError(field, "must be 1 to 64 characters");
  const auto ok_first = [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'); };
  if (!ok_first(name[0])) throw InputError(field, "must start with a lower-case letter or a digit, got \"" + name + "\"");
  for (char c : name)
    if (!ok_first(c) && c != '-' && c != '_' && c != '.')
      throw InputError(field, "may hold only a-z, 0-9, '-', '_' and '.', got \"" + name + "\"");
}

void VehicleProfile::validate() const {
  validate_profile_name(name, "name");
  if (description.size() > 500) throw InputError("description", "must be at most 500 characters");
  vehicle.validate();  // names "vehicle.<field>"
  if (capability) capability->validate(vehicle, "capability");
  planner.validate("planner.");
}

void VehicleProfile::apply_to(PlanRequest& r) const {
  r.vehicle = vehicle;
  r.capability = capability;
  r.options.partial_extensions = planner.partial_extensions;
  r.options.birrt_max_iterations = planner.birrt_max_iterations;
  r.options.birrt_scale_with_map = planner.birrt_scale_with_map;
  r.options.birrt_focus_iterations = planner.birrt_focus_iterations;
  r.options.refine_evaluations = planner.refine_evaluations;
  r.options.w_turn = planner.w_turn;
  r.options.w_terrain = planner.w_terrain;
  r.allow_untraversable_start = planner.allow_untraversable_start;
  r.goal_tolerance = planner.goal_tolerance;
}

const std::vector<VehicleProfile>& builtin_vehicle_profiles() {
  static const std::vector<VehicleProfile> all = [] {
    std::vector<VehicleProfile> v{husky(), husky_paper()};
    for (const auto& p : v) p.validate();
    return v;
  }();
  return all;
}

const VehicleProfile* find_builtin_profile(std::string_view name) {
  for (const auto& p : builtin_vehicle_profiles())
    if (p.name == name) return &p;
  return nullptr;
}

VehicleProfile parse_vehicle_profile(const std::string& text, const std::string& source) {
  return profile_from(json::parse(text, source), source);
}

std::vector<VehicleProfile> load_vehicle_profiles(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot read the profile file");
  std::ostringstream text;
  text << in.rdbuf();
  const json::Value root = json::parse(text.str(), path);
  if (root.kind == json::Value::Kind::Object && root.object.size() == 1 && root.object[0].first == "profiles") {
    const json::Value& list = root.object[0].second;
    if (list.kind != json::Value::Kind::Array) throw InputError(path + ": profiles", "must be an array of profiles");
    std::vector<VehicleProfile> out;
    for (std::size_t i = 0; i < list.array.size(); ++i)
      out.push_back(profile_from(list.array[i], path + ": profiles[" + std::to_string(i) + "]"));
    return out;
  }
  return {profile_from(root, path)};
}

double* vehicle_field(VehicleModel& vehicle, std::string_view name) {
  for (const NamedField& field : kVehicleFields)
    if (name == field.name) return &(vehicle.*field.member);
  return nullptr;
}

const std::string& vehicle_field_names() {
  static const std::string names = [] {
    std::string s;
    for (const NamedField& field : kVehicleFields) s += (s.empty() ? "" : ", ") + std::string(field.name);
    return s;
  }();
  return names;
}

std::string vehicle_profile_json(const VehicleProfile& p) {
  std::ostringstream o;
  o.precision(17);
  o << "{\n  \"name\": \"" << json_escape(p.name) << "\",\n  \"description\": \"" << json_escape(p.description)
    << "\",\n  \"vehicle\": {";
  for (const NamedField& field : kVehicleFields)
    o << (&field == kVehicleFields ? "" : ", ") << "\"" << field.name << "\": " << p.vehicle.*field.member;
  o << "},\n";
  if (p.capability) {
    o << "  \"capability\": {";
    for (const CapabilityField& field : kCapabilityFields)
      o << (&field == kCapabilityFields ? "" : ", ") << "\"" << field.name << "\": " << (*p.capability).*field.member;
    o << "},\n";
  }
  o << "  \"planner\": {\"partial_extensions\": "
    << (p.planner.partial_extensions ? "true" : "false")
    << ", \"birrt_max_iterations\": " << p.planner.birrt_max_iterations
    << ", \"birrt_scale_with_map\": " << (p.planner.birrt_scale_with_map ? "true" : "false")
    << ", \"birrt_focus_iterations\": " << p.planner.birrt_focus_iterations
    << ", \"refine_evaluations\": " << p.planner.refine_evaluations << ", \"w_turn\": " << p.planner.w_turn
    << ", \"w_terrain\": " << p.planner.w_terrain
    << ", \"allow_untraversable_start\": " << (p.planner.allow_untraversable_start ? "true" : "false")
    << ", \"goal_tolerance_m\": " << p.planner.goal_tolerance << "}\n}\n";
  return o.str();
}

}  // namespace muons
