#include "pure_pursuit.hpp"

#include <algorithm>
#include <cmath>

#include "muons/error.hpp"

namespace muons::sim {

PurePursuit::PurePursuit(std::vector<Eigen::Vector2d> path, PursuitParams params) : path_(std::move(path)), p_(params) {
  if (path_.size() < 2) throw InputError("path", "needs at least two points");
  if (!(p_.lookahead > 0)) throw InputError("lookahead", "must be > 0");
  if (!(p_.speed > 0)) throw InputError("speed", "must be > 0");
  cumulative_.push_back(0);
  for (std::size_t i = 1; i < path_.size(); ++i) cumulative_.push_back(cumulative_.back() + (path_[i] - path_[i - 1]).norm());
}

Eigen::Vector2d PurePursuit::point_at(double s) const {
  if (s >= cumulative_.back()) return path_.back();
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  const std::size_t i = std::max<std::size_t>(1, it - cumulative_.begin());
  const double seg = cumulative_[i] - cumulative_[i - 1];
  const double t = seg > 0 ? (s - cumulative_[i - 1]) / seg : 0;
  return path_[i - 1] + t * (path_[i] - path_[i - 1]);
}

DriveCommand PurePursuit::command(double x, double y, double yaw) {
  const Eigen::Vector2d pos(x, y);
  // Nearest point, searched forward from the last one within a few metres of path.
  double best = 1e18;
  for (std::size_t i = segment_; i + 1 < path_.size() && cumulative_[i] <= progress_ + 3 * p_.lookahead + 1; ++i) {
    const Eigen::Vector2d a = path_[i], d = path_[i + 1] - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((pos - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (a + t * d - pos).norm();
    const double s = cumulative_[i] + t * std::sqrt(len2);
    if (dist < best && s >= progress_ - 1e-9) {
      best = dist;
      progress_ = s;
      segment_ = i;
    }
  }
  const Eigen::Vector2d target = point_at(progress_ + p_.lookahead);
  const Eigen::Vector2d d = target - pos;
  const double lx = std::cos(yaw) * d.x() + std::sin(yaw) * d.y();
  const double ly = -std::sin(yaw) * d.x() + std::cos(yaw) * d.y();
  const double l2 = std::max(1e-6, lx * lx + ly * ly);
  DriveCommand c;
  if (lx < 0.1 * std::sqrt(l2)) {  // the target is beside or behind: turn on the spot
    c.v = 0;
    c.omega = std::copysign(p_.max_omega / 2, ly);
    return c;
  }
  c.v = p_.speed;
  c.omega = std::clamp(p_.speed * 2.0 * ly / l2, -p_.max_omega, p_.max_omega);
  return c;
}

}  // namespace muons::sim
