#pragma once
// A Clearpath Husky A200 in DART on a heightmap terrain: the chassis and four wheels with
// the masses, inertias and positions of husky_description, skid steering through SERVO
// wheel actuators with finite torque limits, and the ODE collision detector (the only one
// that handles heightmaps well). DART headers stay in husky.cpp.
#include <memory>

#include "heightmap.hpp"

namespace muons::sim {

struct HuskyParams {
  double time_step = 0.004;          // s (SERVO wheels were stable at 1-5 ms)
  double wheel_torque_limit = 60;    // N m per wheel
  double friction = 1.0;             // tyre-ground, mu1 = mu2
  double max_speed = 1.0;            // m/s
  double max_omega = 2.0;            // rad/s
  double max_accel = 3.0;            // m/s^2
  double max_alpha = 6.0;            // rad/s^2
  double separation_multiplier = 1.875;  // skid-steer compensation of the track width
};

struct DriveCommand {
  double v = 0;      // forward speed (m/s)
  double omega = 0;  // yaw rate (rad/s)
};

struct HuskyState {
  double x = 0, y = 0, z = 0;        // base_link position
  double roll = 0, pitch = 0, yaw = 0;  // REP-103
  double up_z = 1;                   // z of the chassis' up axis: < 0 upside down
  double speed = 0;                  // m/s, horizontal
  double time = 0;                   // s since construction
};

class Husky {
 public:
  Husky(const Heightmap& terrain, HuskyParams params = {});
  ~Husky();
  Husky(const Husky&) = delete;
  Husky& operator=(const Husky&) = delete;

  // Puts the vehicle at rest on the ground at (x, y) facing yaw and lets it settle.
  void place(double x, double y, double yaw);
  // Advances one time step towards the commanded (v, omega), within the rate limits.
  void step(const DriveCommand& command);
  HuskyState state() const;
  const HuskyParams& params() const { return params_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  HuskyParams params_;
};

}  // namespace muons::sim
