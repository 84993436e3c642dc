// Rough climb (only when the vehicle sets rough_climb_base > 0): on bumpy ground a climbing
// vehicle loses grip (a tyre that drops between bumps climbs out from rest), so the steepest
// climb it makes falls with the roughness under it: rough_climb_base - rough_climb_loss x
// the footprint's roughness (rad). The simulated Husky stalled on fractal slopes of 22-33 deg
// with 0.12 m bumps that pass the roughness and pitch limits on their own.
#include <algorithm>

#include "muons/ta_criterion.hpp"

namespace muons {
namespace {

class RoughClimb final : public TaCriterion {
 public:
  TaReason reason() const override { return TaReason{"rough_climb"}; }
  bool needs_points(const VehicleModel&) const override { return false; }
  bool fails(const Footprint& f) const override {
    const VehicleModel& v = f.vehicle;
    if (v.rough_climb_base <= 0) return false;
    const double steepest = std::max(0.0, v.rough_climb_base - v.rough_climb_loss * f.roughness);
    return f.fit->pitch < -steepest;  // climbing is nose up: negative pitch (REP-103)
  }
};

}  // namespace

std::shared_ptr<const TaCriterion> rough_climb_criterion() { return std::make_shared<RoughClimb>(); }

}  // namespace muons
