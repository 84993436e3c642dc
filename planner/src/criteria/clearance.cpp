// Clearance (only when the vehicle sets ground_clearance > 0): the vehicle rests on the
// highest ground under each tyre; ground under the chassis (between the tyres, and the
// overhangs ahead of and behind them) must stay below the plane of those four supports plus
// ground_clearance. The wheel layout is the vehicle model's.
#include <cmath>

#include "muons/ta_criterion.hpp"

namespace muons {
namespace {

class Clearance final : public TaCriterion {
 public:
  TaReason reason() const override { return TaReason::Clearance; }
  bool needs_points(const VehicleModel& v) const override { return v.ground_clearance > 0; }
  bool fails(const Footprint& f) const override {
    const VehicleModel& v = f.vehicle;
    if (v.ground_clearance <= 0) return false;
    const double wu = v.wheelbase / 2, wv = v.track / 2, r = v.tyre_radius, hw = v.tyre_width / 2;
    const auto height = [&](const FootprintPoint& p) { return f.fit->normal.dot(p.d - f.fit->mean); };  // above the plane
    const auto tyre = [&](double u, double vv) {  // index of the tyre whose contact region holds (u, v), or -1
      const int front = std::abs(u - wu) <= r ? 0 : (std::abs(u + wu) <= r ? 2 : -1);
      const int side = std::abs(vv - wv) <= hw ? 0 : (std::abs(vv + wv) <= hw ? 1 : -1);
      return front < 0 || side < 0 ? -1 : front + side;
    };
    double support[4] = {0, 0, 0, 0};  // front-left, front-right, rear-left, rear-right
    bool touched[4] = {false, false, false, false};
    for (const FootprintPoint& p : f.points) {
      const int t = tyre(p.u, p.v);
      if (t < 0) continue;
      const double h = height(p);
      support[t] = touched[t] ? std::max(support[t], h) : h;
      touched[t] = true;
    }
    // The chassis plane through the four supports (least squares: mean, front-rear and left-right slopes).
    const double c0 = (support[0] + support[1] + support[2] + support[3]) / 4;
    const double cu = ((support[0] + support[1]) - (support[2] + support[3])) / (2 * v.wheelbase);
    const double cv = ((support[0] + support[2]) - (support[1] + support[3])) / (2 * v.track);
    for (const FootprintPoint& p : f.points) {
      // Under the chassis (as wide as the track, as long as the footprint), not under a tyre.
      const bool under = std::abs(p.v) <= wv && tyre(p.u, p.v) < 0;
      if (under && height(p) > c0 + cu * p.u + cv * p.v + v.ground_clearance) return true;
    }
    return false;
  }
};

}  // namespace

std::shared_ptr<const TaCriterion> clearance_criterion() { return std::make_shared<Clearance>(); }

}  // namespace muons
