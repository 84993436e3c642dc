#pragma once
// Admission control for plans: at most `workers` run at once and at most `queue` wait, in
// arrival order (FIFO: no waiter is overtaken, so the longest wait is bounded by the queue).
// A request that finds both full is turned away at once (RESOURCE_EXHAUSTED); one whose
// deadline would pass before its turn comes, by the recent plan times, is told so at once
// rather than left waiting; a waiting request gives up as soon as its caller is gone.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>

namespace muons::server {

class PlanPool {
 public:
  using Clock = std::chrono::steady_clock;
  PlanPool(int workers, int queue);

  // Holds a place in the pool (queued, then running) until destroyed.
  class Ticket {
   public:
    Ticket(Ticket&& o) noexcept
        : pool_(o.pool_), id_(o.id_), running_(o.running_), queued_(o.queued_), started_(o.started_), waited_(o.waited_) {
      o.pool_ = nullptr;
    }
    ~Ticket();
    // Waits for its turn and a worker; false when abort() turned true first (polled every few ms).
    bool run_when_ready(const std::function<bool()>& abort);
    // Seconds spent queued (once running).
    double waited_s() const { return waited_; }
    // How long until this queued ticket's turn comes, at the recent plan times (nullopt: no
    // estimate yet, or a worker is free for it).
    std::optional<Clock::duration> expected_wait() const;

   private:
    friend class PlanPool;
    Ticket(PlanPool* pool, uint64_t id) : pool_(pool), id_(id), queued_(Clock::now()) {}
    PlanPool* pool_;
    uint64_t id_;
    bool running_ = false;
    Clock::time_point queued_, started_;
    double waited_ = 0;
  };

  // A place at the back of the queue, or nullopt when workers and queue are all taken.
  std::optional<Ticket> try_enter();

  int workers() const { return workers_; }
  int queue_capacity() const { return queue_; }
  int running() const;
  int queued() const;

 private:
  const int workers_, queue_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  int running_ = 0;
  std::deque<uint64_t> waiting_;  // ticket ids in arrival order
  uint64_t next_id_ = 0;
  double mean_plan_s_ = 0;        // exponentially weighted mean of recent plan durations
  void leave_queue_locked(uint64_t id);
};

}  // namespace muons::server
