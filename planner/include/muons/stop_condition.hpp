#pragma once
// Deadline, work limit and cancellation, polled by every planning loop (each iteration is
// well under a millisecond, so a stop takes effect within 50 ms).
#include <atomic>
#include <chrono>
#include <cstdint>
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
  // Work done (e.g. TA evaluations) has reached the limit: unlike a deadline, the same work on
  // any machine and under any load, so the loop ends at the same point.
  bool exhausted() const { return work_done_ && work_done_() >= work_limit_; }
  bool should_stop() const { return cancelled() || timed_out() || exhausted(); }

  // The same condition, also ending once `work_done()` reaches `limit`.
  StopCondition with_work_limit(std::function<uint64_t()> work_done, uint64_t limit) const {
    StopCondition s = *this;
    s.work_done_ = std::move(work_done);
    s.work_limit_ = limit;
    return s;
  }

 private:
  std::optional<Clock::time_point> deadline_;
  const std::atomic<bool>* cancel_ = nullptr;
  std::function<bool()> is_cancelled_;
  std::function<uint64_t()> work_done_;
  uint64_t work_limit_ = 0;
};

}  // namespace muons
