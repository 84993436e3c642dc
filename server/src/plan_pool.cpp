#include "plan_pool.hpp"

#include <algorithm>
#include <cmath>

namespace muons::server {

PlanPool::PlanPool(int workers, int queue) : workers_(workers), queue_(queue) {}

std::optional<PlanPool::Ticket> PlanPool::try_enter() {
  std::lock_guard<std::mutex> lock(mu_);
  if (running_ + static_cast<int>(waiting_.size()) >= workers_ + queue_) return std::nullopt;
  waiting_.push_back(next_id_);
  return Ticket(this, next_id_++);
}

std::optional<PlanPool::Clock::duration> PlanPool::Ticket::expected_wait() const {
  std::lock_guard<std::mutex> lock(pool_->mu_);
  const auto me = std::find(pool_->waiting_.begin(), pool_->waiting_.end(), id_);
  if (running_ || me == pool_->waiting_.end() || pool_->mean_plan_s_ <= 0) return std::nullopt;
  // Plans that must end before a worker is ours: those running and those queued ahead of us,
  // less the workers (each frees up about every mean plan time).
  const int ahead = pool_->running_ + static_cast<int>(me - pool_->waiting_.begin()) - pool_->workers_ + 1;
  if (ahead <= 0) return std::nullopt;
  const double s = pool_->mean_plan_s_ * static_cast<double>(ahead) / pool_->workers_;
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

void PlanPool::leave_queue_locked(uint64_t id) {
  waiting_.erase(std::remove(waiting_.begin(), waiting_.end(), id), waiting_.end());
}

bool PlanPool::Ticket::run_when_ready(const std::function<bool()>& abort) {
  std::unique_lock<std::mutex> lock(pool_->mu_);
  while (pool_->waiting_.front() != id_ || pool_->running_ >= pool_->workers_) {
    if (abort()) {
      pool_->leave_queue_locked(id_);
      pool_->cv_.notify_all();  // the next in line may now be at the front
      pool_ = nullptr;          // nothing left to release
      return false;
    }
    pool_->cv_.wait_for(lock, std::chrono::milliseconds(5));
  }
  pool_->waiting_.pop_front();
  ++pool_->running_;
  running_ = true;
  started_ = Clock::now();
  waited_ = std::chrono::duration<double>(started_ - queued_).count();
  pool_->cv_.notify_all();  // with workers free, the next in line may start too
  return true;
}

PlanPool::Ticket::~Ticket() {
  if (!pool_) return;
  {
    std::lock_guard<std::mutex> lock(pool_->mu_);
    if (running_) {
      --pool_->running_;
      const double s = std::chrono::duration<double>(Clock::now() - started_).count();
      pool_->mean_plan_s_ = pool_->mean_plan_s_ <= 0 ? s : 0.8 * pool_->mean_plan_s_ + 0.2 * s;
    } else {
      pool_->leave_queue_locked(id_);
    }
  }
  pool_->cv_.notify_all();
}

int PlanPool::running() const {
  std::lock_guard<std::mutex> lock(mu_);
  return running_;
}

int PlanPool::queued() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(waiting_.size());
}

}  // namespace muons::server
