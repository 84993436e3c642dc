#pragma once
// Deadline and cancellation, polled by every planning loop (each iteration is well under
// a millisecond, so a stop takes effect within 50 ms).
#include <atomic>
#include <chrono>
#include <functional>
#include <optional>

namespace muons {

class StopCondition {
 public:
  using Clock = std::chrono::steady_clock;
  StopCondition() = default;
  StopCondition(std::optional<Clock::time_point> deadline, const std::atomic<bool>* cancel,
                std::function<bool()> is_cancelled = {})
      : deadline_(deadline), cancel_(cancel), is_cancelled_(std::move(is_cancelled)) {}

  bool cancelled() const {
    return (cancel_ && cancel_->load(std::memory_order_relaxed)) || (is_cancelled_ && is_cancelled_());
  }
  bool timed_out() const { return deadline_ && Clock::now() >= *deadline_; }
  bool should_stop() const { return cancelled() || timed_out(); }

 private:
  std::optional<Clock::time_point> deadline_;
  const std::atomic<bool>* cancel_ = nullptr;
  std::function<bool()> is_cancelled_;
};

}  // namespace muons
