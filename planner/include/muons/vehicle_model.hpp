#pragma once
// The vehicle as terrain assessment sees it: a footprint and the limits the paper fixes.
// Defaults are the Clearpath Husky A200 and the paper's fixed parameters.
#include <string>

namespace muons {

struct VehicleModel {
  // Footprint patch: chassis length 0.9874 m; width = track 0.5708 m + tyre width 0.1143 m.
  double length = 0.99;
  double width = 0.68;
  // Paper's fixed parameters (radians, metres). Pitch follows REP-103 (positive = nose down).
  double roll_limit = 0.523;     // |roll| < roll_limit
  double pitch_min = -0.61;      // climbing limit
  double pitch_max = 0.785;      // descending limit
  double roughness_limit = 0.19; // the tyre radius
  // Points within the footprint more than patch_band above or below the surface height are
  // not part of the patch; those above it and up to body_height higher are obstacles the
  // chassis would hit; points higher still (a bridge deck, a canopy) are ignored.
  double patch_band = 0.75;
  double body_height = 0.6;
  // A patch needs at least this fraction of the points its area should hold at the map's
  // local spacing, and at least min_patch_points (3: what a plane needs; the density sets the
  // rest), and every cell of its coverage grid occupied.
  double min_fill = 0.3;
  int min_patch_points = 3;
  // Body clearance (not in the paper; 0: not checked). The vehicle rests on the highest
  // ground under each tyre; terrain under the chassis (between the tyres, and the overhangs
  // ahead of and behind them) must stay below the plane of those four supports plus this.
  // The wheel layout is the Husky's: wheelbase, track (centre to centre), tyre radius and width.
  double ground_clearance = 0;
  double wheelbase = 0.512, track = 0.5708, tyre_radius = 0.1651, tyre_width = 0.1143;
  // Tracking margin (not in the paper; 0: none). A tracker drifts off the planned line, so the
  // ground this far beside the footprint, on either side, must pass the roughness and
  // obstacle checks too: the corridor the vehicle may really drive. Roll, pitch, coverage and
  // clearance stay the footprint's own.
  double tracking_margin = 0;
  // Drift margin (not in the paper; 0: none). The vehicle displaced this far to either side
  // of the pose, as a tracker's drift and corner cutting carry it, must pass TA too (its own
  // plane, roll, pitch, roughness, obstacles, coverage): a path may not run along a drop
  // closer than this. Costs two more footprint assessments per pose.
  double drift_margin = 0;
  // Slide (not in the paper; 0: off). On a side slope a skid-steer vehicle slides downhill,
  // further the steeper the roll, and its tracker does not win it back at once: the vehicle
  // displaced slide_per_roll x |roll| (m per rad of the pose's roll) to the downhill side must
  // pass TA too, as with the drift margin (one more footprint assessment per tilted pose).
  double slide_per_roll = 0;
  // Climbing on rough ground (not in the paper; rough_climb_base 0: off). Bumps take a
  // climbing vehicle's grip: besides pitch_min, the steepest climb allowed is rough_climb_base
  // minus rough_climb_loss per metre of the footprint's roughness (rad; TA says
  // "rough_climb"). The simulated Husky climbs 45.1 deg on a smooth ramp, 29.2 with 8 cm bumps.
  double rough_climb_base = 0;  // rad
  double rough_climb_loss = 0;  // rad per m of roughness
  // Limits together (not in the paper; 0: off). Each limit alone lets a pose pass with roll,
  // pitch and roughness all just under theirs; with ta_cost_limit in (0, 1] the pose's TA
  // cost, the mean of the three over their limits (muons::ta_cost), must not exceed it
  // either (TA says "ta_cost").
  double ta_cost_limit = 0;

  // Throws InputError naming the field on a bad value.
  void validate() const;
};

// What the vehicle can drive at most: the limits TA would apply without a safety margin (a
// measured vehicle's figures themselves, where VehicleModel holds them times a margin). A
// plan that finds no way within the vehicle's limits may search again at these
// (PlanRequest::capability); every other field stays the vehicle's.
struct CapabilityLimits {
  double roll_limit = 0;
  double pitch_min = 0;         // climbing (negative)
  double pitch_max = 0;         // descending
  double roughness_limit = 0;
  double ground_clearance = 0;  // 0: not checked

  // The vehicle's own limits (a capability no looser than the vehicle).
  static CapabilityLimits of(const VehicleModel& vehicle);
  // `vehicle` with these limits in place of its own.
  VehicleModel applied_to(const VehicleModel& vehicle) const;
  // A caller who sets one of the five limits on the vehicle means it for both searches:
  // takes `vehicle`'s value of `field` when it is one of them (other fields: nothing to hold).
  void hold(double VehicleModel::*field, const VehicleModel& vehicle);
  bool operator==(const CapabilityLimits& o) const {
    return roll_limit == o.roll_limit && pitch_min == o.pitch_min && pitch_max == o.pitch_max &&
           roughness_limit == o.roughness_limit && ground_clearance == o.ground_clearance;
  }
  // Throws InputError naming "<prefix>.<field>" when a limit is out of range or tighter than
  // `vehicle`'s: a capability never refuses what the vehicle's own limits pass.
  void validate(const VehicleModel& vehicle, const std::string& prefix) const;
};

// How hard a pose is to drive: the mean of |roll|, |pitch| (over the limit in its direction)
// and roughness over the vehicle's limits; 0 on level smooth ground, about 1 at the limits.
// LTO's traversability cost, the refinement's terrain cost and ta_cost_limit's measure.
double ta_cost(const VehicleModel& v, double roll, double pitch, double roughness);

}  // namespace muons
