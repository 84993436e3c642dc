#pragma once
// Admission control for plans: at most `workers` run at once and at most `queue` wait.
// A request that finds both full is turned away at once (RESOURCE_EXHAUSTED) instead of
// piling up; a waiting request gives up as soon as its caller is gone.
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>

namespace muons::server {

class PlanPool {
 public:
  PlanPool(int workers, int queue);

  // Holds a place in the pool (queued, then running) until destroyed.
  class Ticket {
   public:
    Ticket(Ticket&& o) noexcept : pool_(o.pool_), running_(o.running_) { o.pool_ = nullptr; }
    ~Ticket();
    // Waits for a worker; false when abort() turned true first (polled every few ms).
    bool run_when_ready(const std::function<bool()>& abort);

   private:
    friend class PlanPool;
    explicit Ticket(PlanPool* pool) : pool_(pool) {}
    PlanPool* pool_;
    bool running_ = false;
  };

  // A place in the queue, or nullopt when workers and queue are all taken.
  std::optional<Ticket> try_enter();

  int workers() const { return workers_; }
  int queue_capacity() const { return queue_; }
  int running() const;
  int queued() const;

 private:
  const int workers_, queue_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  int running_ = 0, waiting_ = 0;
};

}  // namespace muons::server
