// Obstacle: a point above the patch band and below the body's top (patch_band +
// body_height over the surface), inside the footprint or its tracking corridor, is
// something the chassis would hit. Points higher still (a deck, a canopy) are not.
#include "muons/ta_criterion.hpp"

namespace muons {
namespace {

class Obstacle final : public TaCriterion {
 public:
  TaReason reason() const override { return TaReason::Obstacle; }
  bool needs_points(const VehicleModel&) const override { return false; }
  bool fails(const Footprint& f) const override { return f.above > 0; }
};

}  // namespace

std::shared_ptr<const TaCriterion> obstacle_criterion() { return std::make_shared<Obstacle>(); }

}  // namespace muons
