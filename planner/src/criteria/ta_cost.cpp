// Limits together (only when the vehicle sets ta_cost_limit > 0): roll, pitch and roughness
// each just under its limit pass one by one, but the vehicle meets them at once. The
// simulated Husky's failed drives on train ended mostly where TA passed with all three near
// their limits (a TA cost of 0.4-0.87, median 0.69).
#include "muons/ta_criterion.hpp"

namespace muons {
namespace {

class TaCostLimit final : public TaCriterion {
 public:
  TaReason reason() const override { return TaReason{"ta_cost"}; }
  bool needs_points(const VehicleModel&) const override { return false; }
  bool fails(const Footprint& f) const override {
    const VehicleModel& v = f.vehicle;
    return v.ta_cost_limit > 0 && ta_cost(v, f.fit->roll, f.fit->pitch, f.roughness) > v.ta_cost_limit;
  }
};

}  // namespace

std::shared_ptr<const TaCriterion> ta_cost_criterion() { return std::make_shared<TaCostLimit>(); }

}  // namespace muons
