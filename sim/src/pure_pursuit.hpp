#pragma once
// Pure-pursuit path tracking (Snider 2009, as MUONS uses it): steer towards the point a fixed
// look-ahead distance ahead on the path, with the yaw rate from the curvature of the arc
// through it, at a near-constant forward speed.
#include <Eigen/Core>
#include <vector>

#include "husky.hpp"

namespace muons::sim {

struct PursuitParams {
  double lookahead = 1.0;  // m
  double speed = 1.0;      // m/s
  double max_omega = 2.0;  // rad/s
};

class PurePursuit {
 public:
  // Throws InputError for fewer than two path points or bad parameters.
  PurePursuit(std::vector<Eigen::Vector2d> path, PursuitParams params = {});
  DriveCommand command(double x, double y, double yaw);
  // Arc length along the path of the point nearest the vehicle (never decreases).
  double progress() const { return progress_; }
  double length() const { return cumulative_.back(); }
  const std::vector<Eigen::Vector2d>& path() const { return path_; }
  // The point at arc length s along the path (clamped to its end).
  Eigen::Vector2d point_at(double s) const;

 private:
  std::vector<Eigen::Vector2d> path_;
  std::vector<double> cumulative_;
  PursuitParams p_;
  double progress_ = 0;
  std::size_t segment_ = 0;
};

}  // namespace muons::sim
