#pragma once
// Terrain assessment (TA): is the vehicle safe at pose (x, y, yaw) on this map, and why not?
// A robot-sized patch of points is fitted with a plane, giving roll, pitch and the 3D pose;
// a list of criteria (ta_criterion.hpp: coverage, obstacle, roll, pitch, roughness,
// clearance) judges the patch and the pose against the vehicle's limits.
// The edge check runs TA along a segment at a spacing well below the footprint.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "muons/geometry.hpp"
#include "muons/keep_out.hpp"
#include "muons/ta_criterion.hpp"
#include "muons/terrain_map.hpp"
#include "muons/vehicle_model.hpp"

namespace muons {

struct Assessment {
  bool traversable = false;
  TaReason reason = TaReason::OffMap;
  Pose pose;              // the vehicle's 3D pose on the fitted plane
  double roughness = 0;   // largest per-point roughness in the patch (and its tracking margin)
  int points = 0;         // points in the patch
  bool forgiven = false;  // failed TA (reason says why) but lies in the forgiven start footprint
  bool beside = false;    // failed at the pose displaced by the vehicle's drift_margin or slide (reason: why there)
};

struct EdgeCheck {
  bool ok = true;
  Assessment failure;  // the first failing sample when !ok
  double end_z = 0;    // surface height found at b when ok
  int samples = 0;
  double ta_cost = 0;  // mean TerrainAssessor::ta_cost of the samples assessed, when ok
};

class TerrainAssessor {
 public:
  // Throws InputError("map", ...) when 95 % of the map's area or more is too sparse for this
  // footprint, and the vehicle's own InputError on a bad vehicle model. Sparser parts of an
  // otherwise usable map assess as TaReason::Sparse.
  // `criteria` (null entries refused): what TA checks, in order; the standard ones by default.
  TerrainAssessor(std::shared_ptr<const TerrainMap> map, VehicleModel vehicle,
                  const TaCriteria& criteria = standard_ta_criteria());

  // TA at (x, y) with the surface found by a ray cast down from z_from (default: from above
  // the map; pass a height to pick a level of a multi-level map).
  Assessment assess(double x, double y, double yaw, std::optional<double> z_from = {}) const;
  // The surface assess() judges at (x, y): the cast down from z_from (default: from above the
  // map); nullopt where there is none (assess() says hole or off_map).
  std::optional<double> surface_under(double x, double y, std::optional<double> z_from = {}) const;
  // TA at (x, y) with the surface height already known (e.g. from a ray cast).
  Assessment assess_at(double x, double y, double surface_z, double yaw) const;

  // TA every `spacing` m along a -> b (both ends included), heading a -> b, following the
  // surface from a's height. With check_between false only b is assessed (the paper's
  // behaviour: waypoints only). With end_z, the surface followed must arrive at that height
  // (same_level): an edge cannot change level except along surface it drives.
  EdgeCheck check_edge(const Pose& a, double bx, double by, double spacing, bool check_between = true,
                       std::optional<double> end_z = {}) const;

  // The walk under both the edge check and the planner's steering: samples i = first..n,
  // n = max(1, ceil(length / spacing)), at i/n of the way from a to (bx, by) (the last
  // exactly there), each on the surface found below the previous sample's height (a's before
  // the first) and assessed with heading `yaw`. It stops at the first sample with no surface
  // or failing TA (failure set; end_z the last passing height); `passed` gets each passing
  // sample's index, surface height and assessment.
  struct Walk {
    int steps = 0;            // n
    bool missed = false;      // the walk stopped where no surface was found
    std::optional<Assessment> failure;
    double end_z = 0;
  };
  Walk walk_edge(const Pose& a, double bx, double by, double spacing, double yaw, int first,
                 const std::function<void(int i, double z, const Assessment& a)>& passed = {}) const;

  // How hard a pose is to drive, for costs that keep paths off TA's limits (LTO's
  // traversability, the refinement's terrain cost): the mean of |roll|, |pitch| and
  // roughness over their limits; 0 on level, smooth ground, about 1 at the limits.
  double ta_cost(const Assessment& a) const;

  // Two surface heights at one xy belong to the same level: they differ by less than a step
  // the tyres climb (roughness_limit). Casts of one level from different heights agree exactly.
  bool same_level(double z1, double z2) const { return std::abs(z1 - z2) <= vehicle_.roughness_limit; }

  // Lets poses whose centre lies within `radius` of `centre` (and within the patch band of its
  // height) pass what TA says: the vehicle is already there (PlanRequest's
  // allow_untraversable_start). Their Assessment keeps its reason and has forgiven set. A
  // sample with no surface under it at all still fails, and so does a pose too steep (roll,
  // pitch) that tilts more than the start (`start`, its assessment): standing on a slope
  // excuses no steeper one, standing level none at all.
  void forgive_footprint(const Eigen::Vector3d& centre, double radius, const Assessment& start);
  // The same for a start of unknown attitude: every failure is forgiven, steep poses too.
  void forgive_footprint(const Eigen::Vector3d& centre, double radius);
  // Poses whose footprint reaches into one of these zones (the map's local frame) fail with
  // TaReason::KeepOut, before their points are read; never forgiven.
  void keep_out(std::vector<KeepOutZone> zones) { keep_out_ = std::move(zones); }

  // The height a ray should start at to find the surface `distance` m away from a point at
  // height z, given the vehicle can climb no steeper than its pitch limit.
  double cast_height(double z, double distance) const;
  // The surface under (x, y) within +/- patch_band of height z (the level z names).
  std::optional<double> surface_near(double x, double y, double z) const;
  double max_drop(double distance) const;

  const TerrainMap& map() const { return *map_; }
  const VehicleModel& vehicle() const { return vehicle_; }
  uint64_t evaluations() const { return evaluations_; }
  // The patch TA judges at the map's median spacing: the footprint, grown to 2.5 median point
  // spacings across where the map is coarser (a 3 m rover on a 2 m DTM is judged on 5 x 5 m,
  // the least ground the map resolves a plane on), up to twice the footprint's size (a map
  // coarser still is refused as too sparse); on a map as fine as the vehicle, the footprint.
  // A footprint where the map is locally sparser grows its own patch further, to the same bound.
  double patch_length() const { return patch_length_; }
  double patch_width() const { return patch_width_; }

 private:
  std::shared_ptr<const TerrainMap> map_;
  VehicleModel vehicle_;
  double slope_tan_;
  double patch_length_, patch_width_;
  double max_spacing_;  // local spacing beyond which a footprint cannot be assessed
  void forgive(Assessment& a) const;
  Assessment assess_footprint(double x, double y, double surface_z, double yaw) const;
  TaCriteria patch_criteria_, pose_criteria_;  // before and after the plane fit, each in order
  bool gather_points_ = false;                  // some criterion reads Footprint::points
  std::optional<Eigen::Vector3d> forgiven_centre_;
  double forgiven_radius_ = 0;
  double forgiven_tilt_ = 0;  // the start's tilt (rad): steeper poses are not forgiven
  std::vector<KeepOutZone> keep_out_;
  mutable uint64_t evaluations_ = 0;
};

}  // namespace muons
