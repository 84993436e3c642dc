// Coverage (reason hole): the patch holds enough points, and every part of it has some. A
// share (min_fill) of the points the patch's area holds at the local spacing, and at least
// min_patch_points (default 3: a plane's; the rest follows the density); and every cell of the footprint's grid of about two
// spacings (Footprint::occupied) holding one. An empty cell is a hole, the map's edge or a
// drop-off.
#include <algorithm>
#include <cstdint>

#include "muons/ta_criterion.hpp"

namespace muons {
namespace {

class Coverage final : public TaCriterion {
 public:
  TaReason reason() const override { return TaReason::Hole; }
  Stage stage() const override { return Stage::Patch; }
  bool needs_points(const VehicleModel&) const override { return false; }
  bool fails(const Footprint& f) const override {
    const VehicleModel& v = f.vehicle;
    const double sp = f.spacing;
    const int min_points =
        std::max(v.min_patch_points, static_cast<int>(v.min_fill * f.patch_length * f.patch_width / (sp * sp)));
    if (f.count < min_points) return true;
    const int cells = f.cells_x * f.cells_y;
    const uint64_t all = cells == 64 ? ~uint64_t{0} : (uint64_t{1} << cells) - 1;
    return f.occupied != all;
  }
};

}  // namespace

std::shared_ptr<const TaCriterion> coverage_criterion() { return std::make_shared<Coverage>(); }

}  // namespace muons
