#include "io/worker_pool.hpp"

#include <system_error>
#include <utility>

namespace mecanum::io {

WorkerPool::WorkerPool(std::size_t max_threads, std::chrono::milliseconds idle_timeout)
    : max_threads_(max_threads == 0 ? 1 : max_threads), idle_timeout_(idle_timeout) {}

WorkerPool::~WorkerPool() {
  shutdown();
}

bool WorkerPool::try_run(std::function<void()>& task) {
  std::vector<std::thread> finished;
  bool taken = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (shutdown_) return false;
    reap(finished);
    // Every queued task has a worker reserved for it (idle or starting), so a
    // task never waits behind a long-running connection.
    if (idle_ + starting_ > tasks_.size()) {
      tasks_.push_back(std::move(task));
      taken = true;
    } else if (threads_.size() < max_threads_) {
      auto it = threads_.emplace(threads_.end());
      try {
        // The new worker waits for the mutex, so the task can follow.
        *it = std::thread([this, it] { work(it); });
        ++starting_;
        tasks_.push_back(std::move(task));
        taken = true;
      } catch (const std::system_error&) {
        threads_.erase(it);  // out of threads: refused like a full pool
      }
    }
  }
  if (taken) wake_.notify_one();
  for (auto& t : finished) t.join();
  return taken;
}

void WorkerPool::work(Threads::iterator self) {
  std::unique_lock<std::mutex> lock(mutex_);
  --starting_;
  for (;;) {
    ++idle_;
    const bool woken =
        wake_.wait_for(lock, idle_timeout_, [this] { return !tasks_.empty() || shutdown_; });
    --idle_;
    if (!tasks_.empty()) {  // accepted work is done even during shutdown
      std::function<void()> task = std::move(tasks_.front());
      tasks_.pop_front();
      ++busy_;
      lock.unlock();
      task();
      task = nullptr;  // release captures outside the lock
      lock.lock();
      --busy_;
      continue;
    }
    if (shutdown_ || !woken) break;  // shut down, or idle too long: shrink
  }
  // During shutdown the thread object already belongs to shutdown(), which joins it.
  if (!shutdown_) exited_.push_back(self);
}

void WorkerPool::reap(std::vector<std::thread>& out) {
  // An exited worker has released the mutex for the last time: joining it
  // only waits for its return.
  for (auto it : exited_) {
    out.push_back(std::move(*it));
    threads_.erase(it);
  }
  exited_.clear();
}

void WorkerPool::shutdown() {
  std::vector<std::thread> all;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    shutdown_ = true;
    exited_.clear();
    for (auto& t : threads_) all.push_back(std::move(t));
    threads_.clear();
  }
  wake_.notify_all();
  for (auto& t : all)
    if (t.joinable()) t.join();
}

std::size_t WorkerPool::threads() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return threads_.size() - exited_.size();
}

std::size_t WorkerPool::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return busy_;
}

}  // namespace mecanum::io
