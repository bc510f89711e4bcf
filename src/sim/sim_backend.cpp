#include "sim/sim_backend.hpp"

#include <algorithm>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

namespace mecanum::sim {

SimBackend::SimBackend(const Scene& scene, const WorldConfig& cfg, double speed)
    : world_(scene, cfg),
      speed_(speed),
      seed_(cfg.seed),
      ideal_(cfg.ideal),
      wall_start_(std::chrono::steady_clock::now()) {
  if (!(speed > 0)) throw std::invalid_argument("simulation speed must be > 0");
}

double SimBackend::now() const {
  return world_.now();
}

bool SimBackend::wait_until(double t, const std::atomic<bool>& stop) {
  using namespace std::chrono;
  if (t > world_.now()) world_.advance(t - world_.now());
  // Pace against the wall clock in slices, so that a stop request is seen
  // within a few milliseconds even at speed factors below 1.
  const auto due =
      wall_start_ + duration_cast<steady_clock::duration>(duration<double>(world_.now() / speed_));
  while (!stop) {
    const auto left = due - steady_clock::now();
    if (left <= steady_clock::duration::zero()) return true;
    std::this_thread::sleep_for(std::min<steady_clock::duration>(left, milliseconds(20)));
  }
  return false;
}

std::optional<service::TrackerReading> SimBackend::tracker() {
  const auto s = world_.tracker();
  if (!s || s->t_capture <= last_capture_) return std::nullopt;
  last_capture_ = s->t_capture;
  // What an HTTP poller would see: the answer, stamped when it arrived. The
  // capture time and the outlier flag are the simulator's secrets.
  service::TrackerReading r;
  r.t_receive = world_.now();
  if (s->found) {
    r.kind = service::TrackerReading::Kind::kPose;
    r.body = s->body;
  } else {
    r.kind = service::TrackerReading::Kind::kDropout;
    r.message = "body not found";
  }
  return r;
}

void SimBackend::send(const std::string& bytes) {
  world_.host_write(bytes);
}

std::string SimBackend::receive() {
  return world_.host_read();
}

std::optional<Pose2> SimBackend::truth() const {
  return world_.vehicle().pose();
}

std::string SimBackend::describe() const {
  const std::string fw = world_.vehicle().firmware_state()
                             ? std::string()
                             : ", " + world_.vehicle().firmware_description();
  return fmt::format("simulation (seed {}{}, {}x real time{})", seed_, ideal_ ? ", ideal" : "",
                     speed_, fw);
}

}  // namespace mecanum::sim
