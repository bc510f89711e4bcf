#include "service/plan_executor.hpp"

namespace mecanum::service {

ThreadExecutor::ThreadExecutor(PlanFunction f) : f_(std::move(f)) {
  thread_ = std::thread([this] { loop(); });
}

ThreadExecutor::~ThreadExecutor() {
  closing_ = true;
  {
    std::lock_guard lock(mutex_);
    running_ = false;
  }
  wake_.notify_all();
  thread_.join();  // a running search sees closing_ within 32 steps
}

void ThreadExecutor::submit(const PlanJob& job) {
  {
    std::lock_guard lock(mutex_);
    job_ = job;
    newest_ = job.ticket;
    wanted_ = job.ticket;
    done_.reset();
  }
  wake_.notify_one();
}

std::optional<PlanOutcome> ThreadExecutor::poll() {
  std::unique_lock lock(mutex_, std::try_to_lock);  // the control tick never waits
  if (!lock.owns_lock()) return std::nullopt;
  auto d = std::move(done_);
  done_.reset();
  return d;
}

void ThreadExecutor::loop() {
  for (;;) {
    PlanJob job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return job_.has_value() || !running_; });
      if (!running_) return;
      job = std::move(*job_);
      job_.reset();
    }
    const auto unwanted = [this, ticket = job.ticket] {
      return closing_.load(std::memory_order_relaxed) ||
             wanted_.load(std::memory_order_relaxed) != ticket;
    };
    PlanOutcome out = f_(job, TerminationCondition(unwanted));
    std::lock_guard lock(mutex_);
    if (out.ticket == newest_) done_ = std::move(out);  // superseded results are dropped
  }
}

}  // namespace mecanum::service
