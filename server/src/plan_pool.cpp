#include "plan_pool.hpp"

namespace muons::server {

PlanPool::PlanPool(int workers, int queue) : workers_(workers), queue_(queue) {}

std::optional<PlanPool::Ticket> PlanPool::try_enter() {
  std::lock_guard<std::mutex> lock(mu_);
  if (running_ + waiting_ >= workers_ + queue_) return std::nullopt;
  ++waiting_;
  return Ticket(this);
}

bool PlanPool::Ticket::run_when_ready(const std::function<bool()>& abort) {
  std::unique_lock<std::mutex> lock(pool_->mu_);
  while (pool_->running_ >= pool_->workers_) {
    if (abort()) return false;
    pool_->cv_.wait_for(lock, std::chrono::milliseconds(5));
  }
  --pool_->waiting_;
  ++pool_->running_;
  running_ = true;
  return true;
}

PlanPool::Ticket::~Ticket() {
  if (!pool_) return;
  {
    std::lock_guard<std::mutex> lock(pool_->mu_);
    if (running_) --pool_->running_;
    else --pool_->waiting_;
  }
  pool_->cv_.notify_one();
}

int PlanPool::running() const {
  std::lock_guard<std::mutex> lock(mu_);
  return running_;
}

int PlanPool::queued() const {
  std::lock_guard<std::mutex> lock(mu_);
  return waiting_;
}

}  // namespace muons::server
