#pragma once
// Deadline and cancellation, polled by every planning loop (each iteration is well under
// a millisecond, so a stop takes effect within 50 ms).
#include <atomic>
#include <chrono>
#include <optional>

namespace muons {

class StopCondition {
 public:
  using Clock = std::chrono::steady_clock;
  StopCondition() = default;
  StopCondition(std::optional<Clock::time_point> deadline, const std::atomic<bool>* cancel)
      : deadline_(deadline), cancel_(cancel) {}

  bool cancelled() const { return cancel_ && cancel_->load(std::memory_order_relaxed); }
  bool timed_out() const { return deadline_ && Clock::now() >= *deadline_; }
  bool should_stop() const { return cancelled() || timed_out(); }

 private:
  std::optional<Clock::time_point> deadline_;
  const std::atomic<bool>* cancel_ = nullptr;
};

}  // namespace muons
