#pragma once
// A terrain-assessment criterion: one reason a vehicle may not stand at a pose. The assessor
// gathers the footprint's points and fits the plane once; each criterion in its list judges
// that one footprint, in order, and the first that fails names the verdict. A new criterion
// is a small type (its reason, its stage, its test) in one file, added to the list.
#include <Eigen/Core>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "muons/vehicle_model.hpp"

namespace muons {

// Why TA refused a pose (or Traversable). A name, so a criterion can bring its own; the
// built-in ones are the constants below. The name must outlive the program (a literal).
class TaReason {
 public:
  constexpr explicit TaReason(const char* name) : name_(name) {}
  const char* name() const { return name_; }
  friend bool operator==(TaReason a, TaReason b) { return std::strcmp(a.name_, b.name_) == 0; }
  friend bool operator!=(TaReason a, TaReason b) { return !(a == b); }
  friend bool operator<(TaReason a, TaReason b) { return std::strcmp(a.name_, b.name_) < 0; }

  static const TaReason Traversable;
  static const TaReason OffMap;       // outside the map's extent
  static const TaReason Hole;         // no surface under the pose, too few points in the patch, or
                                      // an empty part of it (a hole, the map's edge, a drop-off)
  static const TaReason Obstacle;     // points above the patch within the vehicle's height
  static const TaReason Roll;         // roll outside (-roll_limit, roll_limit)
  static const TaReason Pitch;        // pitch outside (pitch_min, pitch_max)
  static const TaReason Rough;        // a patch point's roughness above roughness_limit
  static const TaReason LevelChange;  // an edge arrives on another level than its end vertex
  static const TaReason Clearance;    // ground under the chassis reaches above its belly
  static const TaReason Sparse;       // the map is too sparse here to assess the footprint
                                      // (local spacing above 0.8 x the footprint's width:
                                      // a patch twice its size holds fewer than 2.5 across)
  static const TaReason KeepOut;      // the footprint reaches into a keep-out zone (keep_out.hpp)

 private:
  const char* name_;
};
inline constexpr TaReason TaReason::Traversable{"traversable"};
inline constexpr TaReason TaReason::OffMap{"off_map"};
inline constexpr TaReason TaReason::Hole{"hole"};
inline constexpr TaReason TaReason::Obstacle{"obstacle"};
inline constexpr TaReason TaReason::Roll{"roll"};
inline constexpr TaReason TaReason::Pitch{"pitch"};
inline constexpr TaReason TaReason::Rough{"rough"};
inline constexpr TaReason TaReason::LevelChange{"level_change"};
inline constexpr TaReason TaReason::Clearance{"clearance"};
inline constexpr TaReason TaReason::Sparse{"sparse"};
inline constexpr TaReason TaReason::KeepOut{"keep_out"};

inline const char* ta_reason_name(TaReason reason) { return reason.name(); }

// One map point under the footprint, in the vehicle's frame.
struct FootprintPoint {
  double u, v;        // m ahead of and left of the pose
  Eigen::Vector3d d;  // from the surface point under the pose (map axes)
  float roughness;    // the map's per-point roughness
};

// The plane fitted to the footprint's points.
struct PlaneFit {
  Eigen::Vector3d normal;  // unit, upwards
  Eigen::Vector3d mean;    // of the points, from the surface point
  double roll = 0, pitch = 0;
};

// What the assessor found at one pose, for the criteria to judge.
struct Footprint {
  const VehicleModel& vehicle;
  double x, y, surface_z, yaw;
  double spacing;         // the map's local point spacing here
  int count = 0;          // points under the footprint, within the patch band
  // Those points, one by one: filled only when a criterion needs them (needs_points).
  const std::vector<FootprintPoint>& points;
  int above = 0;          // points above the band, within the body's height, in the tracking corridor
  double roughness = 0;   // largest roughness under the footprint and in its tracking corridor
  // The footprint cut into a grid of cells about two spacings wide (at least 0.15 m, at most
  // 8 x 8; cells_x along the heading): a bit per cell (cell j * cells_x + i) holding a point.
  int cells_x = 1, cells_y = 1;
  uint64_t occupied = 0;
  const PlaneFit* fit = nullptr;  // null for Patch-stage criteria
  // The patch judged (m): the footprint, or more where the map is coarser than the vehicle
  // (2.5 local spacings across at least, and no less than TerrainAssessor::patch_length).
  double patch_length = 0, patch_width = 0;
};

class TaCriterion {
 public:
  // Patch: judged before the plane fit (can the patch carry one?). Pose: the vehicle
  // standing on the fitted plane.
  enum class Stage { Patch, Pose };
  virtual ~TaCriterion() = default;
  virtual TaReason reason() const = 0;
  virtual Stage stage() const { return Stage::Pose; }
  // True when the vehicle may not stand here. Called from many threads at once.
  virtual bool fails(const Footprint& f) const = 0;
  // Whether fails() reads Footprint::points for this vehicle (gathering them costs time).
  virtual bool needs_points(const VehicleModel&) const { return true; }
};

// The order TA checks criteria in (within each stage); the first failure names the verdict.
using TaCriteria = std::vector<std::shared_ptr<const TaCriterion>>;

// The built-in criteria, in the paper's order: coverage (hole), obstacle, roll, pitch,
// roughness; then clearance, rough_climb and ta_cost, each only when the vehicle sets it.
const TaCriteria& standard_ta_criteria();

}  // namespace muons
