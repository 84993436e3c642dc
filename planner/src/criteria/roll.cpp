// Roll: the fitted plane tilts the vehicle sideways by roll_limit or more (it tips over).
#include <cmath>

#include "muons/ta_criterion.hpp"

namespace muons {
namespace {

class Roll final : public TaCriterion {
 public:
  TaReason reason() const override { return TaReason::Roll; }
  bool needs_points(const VehicleModel&) const override { return false; }
  bool fails(const Footprint& f) const override { return std::abs(f.fit->roll) >= f.vehicle.roll_limit; }
};

}  // namespace

std::shared_ptr<const TaCriterion> roll_criterion() { return std::make_shared<Roll>(); }

}  // namespace muons
