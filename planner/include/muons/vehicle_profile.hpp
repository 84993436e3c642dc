#pragma once
// A vehicle profile: a ground vehicle as the planner needs it (footprint, wheel layout, TA
// limits, margins) and the planner settings measured best for it. A request names one and may
// override single fields. Built in: "husky", the simulated Husky's measured capability with
// the settings the generalization study chose on its train missions (the default), and
// "husky-paper", the paper's fixed limits and planner. Operators add their own (JSON files,
// the service's PutVehicleProfile); see docs/VEHICLES.md.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "muons/vehicle_model.hpp"

namespace muons {

struct PlanRequest;

// The planner settings a profile carries (PlanOptions and PlanRequest fields of the same names).
struct ProfilePlanner {
  bool partial_extensions = false;
  int birrt_max_iterations = 20000;
  bool birrt_scale_with_map = false;  // the cap grows with maps larger than 100 m x 100 m per footprint
  int birrt_focus_iterations = 0;     // after the cap, sampling where the trees came nearest (0: none)
  int64_t refine_evaluations = 0;   // the refinement's work bound (0: no refinement)
  double w_turn = 0;
  double w_terrain = 0;             // the refinement's terrain cost
  bool allow_untraversable_start = false;
  double goal_tolerance = 0;        // m

  void validate(const std::string& prefix) const;
};

struct VehicleProfile {
  std::string name;         // [a-z0-9][a-z0-9._-]*, at most 64 characters
  std::string description;  // one line for listings
  VehicleModel vehicle;
  // The vehicle without its margin (a measured vehicle's figures themselves): a plan that
  // finds no way within `vehicle`'s limits searches again at these (PlanRequest::capability).
  // Unset: no second search.
  std::optional<CapabilityLimits> capability;
  ProfilePlanner planner;

  // InputError naming the field ("name", "vehicle.roll_limit", "planner.w_turn", ...).
  void validate() const;
  // The request's vehicle and planner settings become the profile's (its endpoints,
  // parameters and seed stay).
  void apply_to(PlanRequest& request) const;
};

inline constexpr std::string_view kDefaultVehicleProfile = "husky";

// The built-in profiles, "husky" first.
const std::vector<VehicleProfile>& builtin_vehicle_profiles();
// nullptr when no built-in profile has this name.
const VehicleProfile* find_builtin_profile(std::string_view name);
// InputError naming `field` unless `name` is a valid profile name.
void validate_profile_name(const std::string& name, const std::string& field);

// A profile from JSON: {"name": ..., "description": ..., "vehicle": {VehicleLimits fields},
// "planner": {ProfilePlanner fields}} (snake_case or the lowerCamelCase protobuf JSON writes).
// Unset fields take husky-paper's, the paper's vehicle; unknown fields are refused. Errors
// name `source` and the field.
VehicleProfile parse_vehicle_profile(const std::string& json, const std::string& source);
// The same JSON, every field written.
std::string vehicle_profile_json(const VehicleProfile& profile);
// The VehicleModel member a VehicleLimits field names ("roll_limit", ...; the names profiles
// and requests use), nullptr for any other name.
double* vehicle_field(VehicleModel& vehicle, std::string_view name);
// Those names, comma-separated, for errors.
const std::string& vehicle_field_names();
// A file of one profile, or of {"profiles": [...]}.
std::vector<VehicleProfile> load_vehicle_profiles(const std::string& path);

}  // namespace muons
