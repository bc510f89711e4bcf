#include "service/vehicle_service.hpp"

#include <chrono>

#include <fmt/format.h>

namespace mecanum::service {

VehicleService::VehicleService(const Scene& scene, std::unique_ptr<VehicleBackend> backend,
                               const ServiceConfig& cfg)
    : cfg_(cfg),
      backend_(std::move(backend)),
      engine_(scene, cfg.engine, backend_->simulated_clock()),
      state_(std::make_shared<ServiceState>()) {}

VehicleService::~VehicleService() {
  shutdown();
}

Result<bool> VehicleService::start(const std::atomic<bool>& abort) {
  using R = Result<bool>;
  running_ = true;
  thread_ = std::thread([this] { loop(); });
  // Bounded by the start-up timeouts in service time (the simulation runs
  // faster than the wall clock) and by a wall-clock guard.
  const auto wall_end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  const double limit = std::max(cfg_.engine.first_pose_timeout, cfg_.engine.version_timeout);
  for (;;) {
    const auto s = state();
    if (engine_ready_) return R::ok(true);
    if (abort) return R::fail("interrupted while starting");
    if (!running_) return R::fail("the control loop ended");
    if (s->t > limit || std::chrono::steady_clock::now() > wall_end) {
      std::lock_guard lock(state_mutex_);
      return R::fail(startup_status_);
    }
    // Short: a simulation runs far ahead of the wall clock while we sleep.
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

CommandResult VehicleService::call(Action a) {
  auto p = std::make_shared<Pending>();
  p->action = std::move(a);
  auto answer = p->done.get_future();
  {
    std::lock_guard lock(queue_mutex_);
    queue_.push_back(p);
  }
  queue_changed_.notify_one();
  if (answer.wait_for(std::chrono::duration<double>(cfg_.command_timeout)) !=
      std::future_status::ready) {
    CommandResult r;
    r.kind = CommandResult::Kind::kUnavailable;
    r.message = "the control loop did not answer in time";
    r.mode = state()->mode;
    return r;
  }
  return answer.get();
}

CommandResult VehicleService::submit(const MissionRequest& req) {
  return call([req](MissionEngine& e, double t) { return e.submit(req, t); });
}
CommandResult VehicleService::pause() {
  return call([](MissionEngine& e, double t) { return e.pause(t); });
}
CommandResult VehicleService::resume() {
  return call([](MissionEngine& e, double t) { return e.resume(t); });
}
CommandResult VehicleService::cancel() {
  return call([](MissionEngine& e, double t) { return e.cancel(t); });
}
CommandResult VehicleService::estop() {
  return call([](MissionEngine& e, double t) { return e.estop(t); });
}
CommandResult VehicleService::unlock() {
  return call([](MissionEngine& e, double t) { return e.unlock(t); });
}
CommandResult VehicleService::set_obstacles(const std::vector<Obstacle>& obstacles) {
  return call(
      [obstacles](MissionEngine& e, double t) { return e.set_virtual_obstacles(obstacles, t); });
}

std::shared_ptr<const ServiceState> VehicleService::state() const {
  std::lock_guard lock(state_mutex_);
  return state_;
}

std::vector<MissionInfo> VehicleService::history() const {
  std::lock_guard lock(state_mutex_);
  return history_;
}

std::vector<std::pair<std::shared_ptr<VehicleService::Pending>, CommandResult>>
VehicleService::drain(double t) {
  std::deque<std::shared_ptr<Pending>> q;
  {
    std::lock_guard lock(queue_mutex_);
    q.swap(queue_);
  }
  std::vector<std::pair<std::shared_ptr<Pending>, CommandResult>> answers;
  for (auto& p : q) answers.emplace_back(p, p->action(engine_, t));
  return answers;
}

bool VehicleService::idle_without_commands() {
  const ServiceState& s = engine_.state();
  // A mission taken but not planned yet is still idle: its plan comes with the ticks.
  if (!engine_ready_ || s.mode != Mode::kIdle || !engine_.at_rest() || engine_.planning() ||
      (s.mission && !s.mission->ended()))
    return false;
  std::lock_guard lock(queue_mutex_);
  return queue_.empty();
}

void VehicleService::record(const std::optional<TrackerReading>& tracker) {
  if (log_skip_++ % log_stride_ != 0) return;
  SessionSample s{engine_.last_record(), backend_->truth(), std::nullopt, std::nullopt};
  if (tracker && tracker->kind == TrackerReading::Kind::kPose)
    s.tracker = vehicle_pose_from_body(cfg_.engine.mount, tracker->body);
  if (const auto& tel = engine_.link().telemetry())
    s.telemetry =
        TelemetrySample{tel->t, tel->report.ramped, tel->report.wheel_speed, tel->report.odometry};
  log_.push_back(std::move(s));
  if (log_.size() >= cfg_.log_limit) {
    // Thin out evenly: keep every second sample, record half as often from now on.
    std::size_t j = 0;
    for (std::size_t i = 0; i < log_.size(); i += 2) log_[j++] = log_[i];
    log_.resize(j);
    log_stride_ *= 2;
  }
}

void VehicleService::loop() {
  const double dt = 1.0 / cfg_.engine.rate_hz;
  double next = backend_->now();
  while (!stop_loop_) {
    if (cfg_.hold_while_idle && backend_->simulated_clock() && idle_without_commands()) {
      // Until a command comes or the loop is to stop (the script always sends one, and
      // shutdown is one); bounded by the timeout all the same.
      std::unique_lock lock(queue_mutex_);
      queue_changed_.wait_for(lock, std::chrono::milliseconds(10),
                              [&] { return !queue_.empty() || stop_loop_; });
      continue;
    }
    next += dt;
    if (!backend_->wait_until(next, stop_loop_)) break;
    const double t = backend_->now();
    if (t > next + 5 * dt) {  // the machine stalled: do not try to catch up tick by tick
      ++overruns_;
      next = t;
    }
    if (hook_) hook_(t);
    auto answers = drain(t);
    TickInput in;
    in.t = t;
    in.tracker = backend_->tracker();
    in.link_bytes = backend_->receive();
    in.link_connected = backend_->link_connected();
    const std::string out = engine_.tick(in);
    if (!out.empty()) backend_->send(out);
    record(in.tracker);
    auto snap = std::make_shared<ServiceState>(engine_.state());
    snap->truth = backend_->truth();
    const bool ready = engine_.ready();
    std::string status = ready ? std::string() : engine_.startup_status(t);
    {
      std::lock_guard lock(state_mutex_);
      state_ = std::move(snap);
      if (history_.size() != engine_.history().size() ||
          (!history_.empty() && history_.back().id != engine_.history().back().id))
        history_.assign(engine_.history().begin(), engine_.history().end());
      startup_status_ = std::move(status);
    }
    engine_ready_ = ready;
    engine_rest_ = engine_.at_rest();
    // Answered once the state shows the command's effect, so that a caller
    // reading the state right after the answer sees it.
    for (auto& [p, r] : answers) p->done.set_value(r);
  }
  // Whatever ended the loop: leave the vehicle commanded to stop.
  backend_->send(engine_.final_stop(backend_->now()));
  running_ = false;
  // Answer commands that raced with the end, so no caller waits for nothing.
  std::lock_guard lock(queue_mutex_);
  for (auto& p : queue_) {
    CommandResult r;
    r.kind = CommandResult::Kind::kUnavailable;
    r.message = "the service is shutting down";
    p->done.set_value(r);
  }
  queue_.clear();
}

void VehicleService::shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  if (running_) {
    call([](MissionEngine& e, double t) {
      e.begin_shutdown(t);
      return CommandResult{};
    });
    // Wait (bounded) for the controlled stop along the path: the braking
    // time at the scene's limits plus a margin, in service time.
    const Limits& lim = engine_.scene().limits;
    const double t_end = state()->t + lim.v / lim.a + 1.0;
    const auto wall_end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (running_ && std::chrono::steady_clock::now() < wall_end) {
      const auto s = state();
      if (engine_rest_ || s->t > t_end) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  {
    // Under the queue's lock: the idle hold checks stop_loop_ under it before it waits.
    std::lock_guard lock(queue_mutex_);
    stop_loop_ = true;
  }
  queue_changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

}  // namespace mecanum::service
