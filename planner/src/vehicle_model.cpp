#include "muons/vehicle_model.hpp"

#include <cmath>

#include "muons/error.hpp"

namespace muons {
namespace {
void positive(const char* field, double v) {
  if (!std::isfinite(v) || v <= 0) throw InputError(std::string("vehicle.") + field, "must be a finite number > 0, got " + std::to_string(v));
}
// Bounds no ground vehicle comes near; beyond them every assessment would scan a whole map
// (found by fuzzing: a 1e15 m wide footprint).
void at_most(const char* field, double v, double max) {
  if (v > max)
    throw InputError(std::string("vehicle.") + field, "must be at most " + std::to_string(max) + ", got " + std::to_string(v));
}
}  // namespace

void VehicleModel::validate() const {
  positive("length", length);
  positive("width", width);
  at_most("length", length, 50);
  at_most("width", width, 50);
  positive("roll_limit", roll_limit);
  if (roll_limit >= M_PI / 2) throw InputError("vehicle.roll_limit", "must be below pi/2");
  if (!std::isfinite(pitch_min) || pitch_min >= 0 || pitch_min <= -M_PI / 2)
    throw InputError("vehicle.pitch_min", "must be in (-pi/2, 0), got " + std::to_string(pitch_min));
  if (!std::isfinite(pitch_max) || pitch_max <= 0 || pitch_max >= M_PI / 2)
    throw InputError("vehicle.pitch_max", "must be in (0, pi/2), got " + std::to_string(pitch_max));
  positive("roughness_limit", roughness_limit);
  positive("patch_band", patch_band);
  at_most("roughness_limit", roughness_limit, 10);
  at_most("patch_band", patch_band, 10);
  if (!std::isfinite(body_height) || body_height < 0) throw InputError("vehicle.body_height", "must be >= 0");
  at_most("body_height", body_height, 20);
  if (!std::isfinite(min_fill) || min_fill < 0 || min_fill > 1) throw InputError("vehicle.min_fill", "must be in [0, 1]");
  if (min_patch_points < 3) throw InputError("vehicle.min_patch_points", "must be >= 3 (a plane needs three points)");
  at_most("min_patch_points", min_patch_points, 1e6);
  if (!std::isfinite(ground_clearance) || ground_clearance < 0)
    throw InputError("vehicle.ground_clearance", "must be a finite number >= 0 (0: not checked)");
  at_most("ground_clearance", ground_clearance, 10);
  if (!std::isfinite(tracking_margin) || tracking_margin < 0)
    throw InputError("vehicle.tracking_margin", "must be a finite number >= 0 (0: none)");
  at_most("tracking_margin", tracking_margin, 10);
  if (!std::isfinite(drift_margin) || drift_margin < 0)
    throw InputError("vehicle.drift_margin", "must be a finite number >= 0 (0: none)");
  at_most("drift_margin", drift_margin, 10);
  if (!std::isfinite(slide_per_roll) || slide_per_roll < 0)
    throw InputError("vehicle.slide_per_roll", "must be a finite number >= 0 (m per rad of roll; 0: none)");
  at_most("slide_per_roll", slide_per_roll, 20);
  if (!std::isfinite(rough_climb_base) || rough_climb_base < 0 || rough_climb_base >= M_PI / 2)
    throw InputError("vehicle.rough_climb_base", "must be in [0, pi/2) (rad; 0: off), got " + std::to_string(rough_climb_base));
  if (!std::isfinite(rough_climb_loss) || rough_climb_loss < 0)
    throw InputError("vehicle.rough_climb_loss", "must be a finite number >= 0 (rad per m of roughness)");
  at_most("rough_climb_loss", rough_climb_loss, 1000);
  if (!std::isfinite(ta_cost_limit) || ta_cost_limit < 0 || ta_cost_limit > 1)
    throw InputError("vehicle.ta_cost_limit", "must be in [0, 1] (the mean of roll, pitch and roughness over their "
                                              "limits; 0: off), got " + std::to_string(ta_cost_limit));
  // The wheel layout is read only with a clearance check, but a profile stores it: never a
  // number that cannot be written and read back.
  positive("wheelbase", wheelbase);
  positive("track", track);
  positive("tyre_radius", tyre_radius);
  positive("tyre_width", tyre_width);
  at_most("wheelbase", wheelbase, 50);
  at_most("track", track, 50);
  at_most("tyre_radius", tyre_radius, 10);
  at_most("tyre_width", tyre_width, 10);
  if (ground_clearance > 0) {
    if (wheelbase > length) throw InputError("vehicle.wheelbase", "must not exceed the footprint length");
    if (track > width) throw InputError("vehicle.track", "the wheel centres must lie inside the footprint width");
  }
}

CapabilityLimits CapabilityLimits::of(const VehicleModel& v) {
  return {v.roll_limit, v.pitch_min, v.pitch_max, v.roughness_limit, v.ground_clearance};
}

VehicleModel CapabilityLimits::applied_to(const VehicleModel& vehicle) const {
  VehicleModel v = vehicle;
  v.roll_limit = roll_limit;
  v.pitch_min = pitch_min;
  v.pitch_max = pitch_max;
  v.roughness_limit = roughness_limit;
  v.ground_clearance = ground_clearance;
  return v;
}

void CapabilityLimits::hold(double VehicleModel::*field, const VehicleModel& vehicle) {
  if (field == &VehicleModel::roll_limit) roll_limit = vehicle.roll_limit;
  if (field == &VehicleModel::pitch_min) pitch_min = vehicle.pitch_min;
  if (field == &VehicleModel::pitch_max) pitch_max = vehicle.pitch_max;
  if (field == &VehicleModel::roughness_limit) roughness_limit = vehicle.roughness_limit;
  if (field == &VehicleModel::ground_clearance) ground_clearance = vehicle.ground_clearance;
}

void CapabilityLimits::validate(const VehicleModel& vehicle, const std::string& prefix) const {
  try {
    applied_to(vehicle).validate();
  } catch (const InputError& e) {  // the same checks as the vehicle's, named as the capability's
    const std::string field = e.field().rfind("vehicle.", 0) == 0 ? e.field().substr(8) : e.field();
    throw InputError(prefix + "." + field, std::string(e.what()).substr(e.field().size() + 2));
  }
  const auto looser = [&](const char* field, bool ok, double mine, double vehicles) {
    if (!ok)
      throw InputError(prefix + "." + field, "is tighter than the vehicle's own limit (" + std::to_string(mine) + " against " +
                                                 std::to_string(vehicles) + "): a capability is the vehicle without its margin");
  };
  looser("roll_limit", roll_limit >= vehicle.roll_limit, roll_limit, vehicle.roll_limit);
  looser("pitch_min", pitch_min <= vehicle.pitch_min, pitch_min, vehicle.pitch_min);
  looser("pitch_max", pitch_max >= vehicle.pitch_max, pitch_max, vehicle.pitch_max);
  looser("roughness_limit", roughness_limit >= vehicle.roughness_limit, roughness_limit, vehicle.roughness_limit);
  looser("ground_clearance", ground_clearance == 0 || ground_clearance >= vehicle.ground_clearance, ground_clearance,
         vehicle.ground_clearance);
  if (ground_clearance > 0 && vehicle.ground_clearance == 0)
    throw InputError(prefix + ".ground_clearance", "checks a clearance the vehicle's own limits do not (0: not checked)");
}

double ta_cost(const VehicleModel& v, double roll, double pitch, double roughness) {
  const double pitch_limit = pitch < 0 ? -v.pitch_min : v.pitch_max;
  return (std::abs(roll) / v.roll_limit + std::abs(pitch) / pitch_limit + roughness / v.roughness_limit) / 3.0;
}

}  // namespace muons
