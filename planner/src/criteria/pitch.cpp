// Pitch: the fitted plane is steeper than the vehicle climbs (pitch <= pitch_min, nose up)
// or descends (pitch >= pitch_max, nose down; REP-103).
#include "muons/ta_criterion.hpp"

namespace muons {
namespace {

class Pitch final : public TaCriterion {
 public:
  TaReason reason() const override { return TaReason::Pitch; }
  bool needs_points(const VehicleModel&) const override { return false; }
  bool fails(const Footprint& f) const override {
    return f.fit->pitch <= f.vehicle.pitch_min || f.fit->pitch >= f.vehicle.pitch_max;
  }
};

}  // namespace

std::shared_ptr<const TaCriterion> pitch_criterion() { return std::make_shared<Pitch>(); }

}  // namespace muons
