// Roughness (reason rough): a point under the footprint or in its tracking corridor has a
// roughness (the largest step along the normal around it) above roughness_limit.
#include "muons/ta_criterion.hpp"

namespace muons {
namespace {

class Roughness final : public TaCriterion {
 public:
  TaReason reason() const override { return TaReason::Rough; }
  bool needs_points(const VehicleModel&) const override { return false; }
  bool fails(const Footprint& f) const override { return f.roughness > f.vehicle.roughness_limit; }
};

}  // namespace

std::shared_ptr<const TaCriterion> roughness_criterion() { return std::make_shared<Roughness>(); }

}  // namespace muons
