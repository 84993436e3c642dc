#include "drive.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

#include "muons/error.hpp"

namespace muons::sim {

void validate_recoveries(int n, const std::string& field) {
  if (n < 0 || n > DriveOptions::StallRecovery::kMaxAttempts)
    throw InputError(field, "must be in [0, " + std::to_string(DriveOptions::StallRecovery::kMaxAttempts) +
                                "] (stall recoveries per drive), got " + std::to_string(n));
}

const char* drive_outcome_name(DriveOutcome o) {
  switch (o) {
    case DriveOutcome::Success: return "success";
    case DriveOutcome::RolledOver: return "rolled_over";
    case DriveOutcome::Stuck: return "stuck";
    case DriveOutcome::TimedOut: return "timed_out";
    case DriveOutcome::LeftMap: return "left_map";
    case DriveOutcome::ShortOfGoal: return "short_of_goal";
  }
  return "unknown";
}

DriveResult drive_path(Husky& husky, const Heightmap& terrain, const std::vector<Eigen::Vector2d>& path,
                       const DriveOptions& o, const DriveHook& hook) {
  PurePursuit pursuit(path, o.pursuit);
  DriveResult r;
  const Eigen::Vector2d goal = o.goal.value_or(path.back());
  Eigen::Vector2d end = path.back();  // of the path driven now
  bool goal_beyond = (goal - end).norm() > 1e-6;
  double limit = std::max(o.min_timeout, o.timeout_factor * pursuit.length() / o.pursuit.speed);
  double since_hook = 0;  // m covered since the hook was last called
  const double t0 = husky.state().time;
  HuskyState s = husky.state();
  Eigen::Vector3d last(s.x, s.y, s.z);
  r.trajectory.push_back(last);
  std::deque<std::pair<double, Eigen::Vector2d>> window;  // recent positions, for the stuck test
  const double progress_window = std::min(o.progress_window, o.stuck_seconds);  // the window holds stuck_seconds
  double next_record = t0 + o.record_period;
  bool backing = false;  // up, out of a stall
  Eigen::Vector2d stalled_at = Eigen::Vector2d::Zero();
  double backing_since = 0;
  for (;;) {
    husky.step(backing ? DriveCommand{-o.recovery.speed, 0} : pursuit.command(s.x, s.y, s.yaw));
    s = husky.state();
    const double t = s.time - t0;
    const Eigen::Vector3d here(s.x, s.y, s.z);
    if (s.time >= next_record) {
      r.traversed += (here - last).norm();
      since_hook += (here - last).head<2>().norm();
      last = here;
      r.trajectory.push_back(here);
      next_record += o.record_period;
      if (hook.every > 0 && since_hook >= hook.every && !backing) {
        since_hook = 0;
        if (auto next = hook.call(s); next && next->size() >= 2) {
          pursuit = PurePursuit(std::move(*next), o.pursuit);
          end = pursuit.path().back();
          goal_beyond = (goal - end).norm() > 1e-6;
          // The new path gets the time the old one would have: as long as it needs from here.
          limit = std::max(limit, t + o.timeout_factor * pursuit.length() / o.pursuit.speed);
        }
      }
      window.emplace_back(t, here.head<2>());
      while (!window.empty() && window.front().first < t - o.stuck_seconds) window.pop_front();
      for (auto it = window.rbegin(); it != window.rend(); ++it)
        if (it->first <= t - progress_window + 0.5 * o.record_period) {  // the newest sample that old
          r.least_progress = std::min(r.least_progress, (here.head<2>() - it->second).norm());
          break;
        }
    }
    const auto finish = [&](DriveOutcome out) {
      r.traversed += (here - last).norm();
      r.trajectory.push_back(here);
      r.outcome = out;
      r.time_s = t;
      r.final_state = s;
      return r;
    };
    // At the goal, and at the end of the path (which may pass near its own end earlier).
    const bool at_end = pursuit.progress() >= pursuit.length() - o.goal_tolerance - o.pursuit.lookahead;
    if ((here.head<2>() - goal).norm() <= o.goal_tolerance && at_end) return finish(DriveOutcome::Success);
    if (goal_beyond && at_end && (here.head<2>() - end).norm() <= o.end_reached)
      return finish(DriveOutcome::ShortOfGoal);
    if (std::abs(s.roll) > o.rollover_angle || std::abs(s.pitch) > o.rollover_angle || s.up_z < 0.3)
      return finish(DriveOutcome::RolledOver);
    if (!terrain.contains(s.x, s.y)) return finish(DriveOutcome::LeftMap);
    if (backing) {
      if ((here.head<2>() - stalled_at).norm() >= o.recovery.backup) {
        backing = false;
        window.clear();  // a new stall is judged over stuck_seconds from here
      } else if (t - backing_since > o.stuck_seconds) {
        return finish(DriveOutcome::Stuck);  // it cannot back out either
      }
    } else if (t > o.stuck_seconds && !window.empty() && window.front().first <= t - o.stuck_seconds + 2 * o.record_period &&
               (window.back().second - window.front().second).norm() < o.stuck_distance) {
      if (r.recoveries >= o.recovery.attempts) return finish(DriveOutcome::Stuck);
      ++r.recoveries;
      backing = true;
      stalled_at = here.head<2>();
      backing_since = t;
      // The time the stall, the backup and driving that ground again take is not held against it.
      limit += o.stuck_seconds + o.recovery.backup / o.recovery.speed + o.recovery.backup / o.pursuit.speed;
    }
    if (t > limit) return finish(DriveOutcome::TimedOut);
  }
}

}  // namespace muons::sim
