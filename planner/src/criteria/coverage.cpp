// Coverage (reason hole): the patch holds enough points, and every part of the footprint has
// some. A share (min_fill) of the points the footprint's area holds at the local spacing,
// and at least min_patch_points; and every cell of a grid of about two spacings (at most
// 8 x 8) occupied. An empty cell is a hole, the map's edge or a drop-off.
#include <algorithm>
#include <cstdint>

#include "muons/ta_criterion.hpp"

namespace muons {
namespace {

class Coverage final : public TaCriterion {
 public:
  TaReason reason() const override { return TaReason::Hole; }
  Stage stage() const override { return Stage::Patch; }
  bool fails(const Footprint& f) const override {
    const VehicleModel& v = f.vehicle;
    const double sp = f.spacing;
    const int min_points = std::max(v.min_patch_points, static_cast<int>(v.min_fill * v.length * v.width / (sp * sp)));
    if (static_cast<int>(f.points.size()) < min_points) return true;
    const double cell = std::max(2.0 * sp, 0.15);
    const int nx = std::clamp(static_cast<int>(v.length / cell), 1, 8);
    const int ny = std::clamp(static_cast<int>(v.width / cell), 1, 8);
    const double hl = v.length / 2, hw = v.width / 2;
    uint64_t covered = 0;  // a bit per cell
    for (const FootprintPoint& p : f.points) {
      const int ci = std::min(nx - 1, static_cast<int>((p.u + hl) / v.length * nx));
      const int cj = std::min(ny - 1, static_cast<int>((p.v + hw) / v.width * ny));
      covered |= uint64_t{1} << (cj * nx + ci);
    }
    const uint64_t all = nx * ny == 64 ? ~uint64_t{0} : (uint64_t{1} << (nx * ny)) - 1;
    return covered != all;
  }
};

}  // namespace

std::shared_ptr<const TaCriterion> coverage_criterion() { return std::make_shared<Coverage>(); }

}  // namespace muons
