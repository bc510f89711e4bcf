#pragma once
// A thread pool that grows on demand up to a hard cap and shrinks when idle.
//
// Why not a fixed pool: the HTTP server (cpp-httplib) gives every connection a
// worker for its whole life, so open event streams, idle keep-alive and
// half-sent connections each hold one. A fixed pool of 8 is starved by 8 such
// connections and a control request waits behind them; this pool starts a new
// thread instead, until max_threads, and then refuses work (the caller answers
// 503) rather than queueing it behind connections that may never finish.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <list>
#include <mutex>
#include <thread>
#include <vector>

namespace mecanum::io {

class WorkerPool {
 public:
  /// idle_timeout: a worker without work for this long ends (the pool shrinks).
  WorkerPool(std::size_t max_threads, std::chrono::milliseconds idle_timeout);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Runs `task` on an idle worker or on a new one while fewer than max_threads
  /// exist. False when all max_threads are busy or the pool is shut down; `task`
  /// is then left untouched for the caller to deal with.
  bool try_run(std::function<void()>& task);
  /// Refuses new work, lets running and already accepted tasks finish, joins
  /// every thread. Bounded by the tasks themselves (they must end on their own).
  void shutdown();

  [[nodiscard]] std::size_t threads() const;  ///< live workers
  [[nodiscard]] std::size_t busy() const;     ///< workers running a task

 private:
  using Threads = std::list<std::thread>;
  void work(Threads::iterator self);
  void reap(std::vector<std::thread>& out);  // with mutex_ held

  const std::size_t max_threads_;
  const std::chrono::milliseconds idle_timeout_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::list<std::function<void()>> tasks_;  // never longer than idle_ + starting_
  Threads threads_;                         // live and exited-but-unjoined workers
  std::vector<Threads::iterator> exited_;   // workers that ended, to be joined
  std::size_t idle_ = 0;                    // waiting for a task
  std::size_t starting_ = 0;                // started, not yet waiting
  std::size_t busy_ = 0;
  bool shutdown_ = false;
};

}  // namespace mecanum::io
