#include "runtime/realtime_run.hpp"

#include <chrono>
#include <cmath>
#include <thread>

#include <fmt/format.h>

#include "control/legacy_convention.hpp"
#include "io/serial_port.hpp"
#include "io/tracker_client.hpp"
#include "runtime/vehicle_command.hpp"

namespace mecanum {

RunResult run_realtime(const Scene& scene, const RealtimeOptions& o, const std::atomic<bool>& abort,
                       const ProgressFn& progress) {
  using Clock = std::chrono::steady_clock;
  RunResult r;
  auto fail = [&](DriveStatus s, std::string why) {
    r.status = s;
    r.message = std::move(why);
    r.metrics.stop_reason = r.message;
    return r;
  };
  auto client = io::TrackerClient::connect(o.tracker_url);
  if (!client) return fail(DriveStatus::kAborted, client.error());
  auto tracker = std::move(client).take();
  // The start pose comes from the tracker (the scene's start is ignored).
  std::optional<io::TrackerBody> first;
  std::string why = "no answer";
  for (auto end = Clock::now() + std::chrono::duration<double>(o.first_pose_timeout);
       Clock::now() < end && !abort;) {
    auto b = tracker->body(o.run.body_distance, o.body_tolerance);
    if (b) {
      first = *b;
      break;
    }
    why = b.error();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (!first) return fail(DriveStatus::kPoseLost, "the tracker does not see the vehicle: " + why);
  const Pose2 start = vehicle_pose_from_body(o.run.drive.mount, first->pose);
  if (!prepare_drive(scene, start, o.run, r)) return r;

  io::SerialLink link(o.serial, o.baud);
  if (!link.ensure_open()) return fail(DriveStatus::kLinkLost, "vehicle: " + link.last_error());
  if (!o.legacy) {  // the firmware must answer before anything moves
    link.send_line("$I");
    bool answered = false;
    for (auto end = Clock::now() + std::chrono::seconds(2); Clock::now() < end && !answered;) {
      for (const auto& l : link.poll_lines()) answered = answered || l.rfind("[VER:", 0) == 0;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!answered)
      return fail(DriveStatus::kLinkLost,
                  fmt::format("the vehicle on {} does not answer $I", o.serial));
  }

  const auto t0 = Clock::now();
  auto now = [t0] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  io::TrackerPoller poller(std::move(tracker), o.run.body_distance, o.body_tolerance,
                           o.run.drive.rate_hz, now);
  DriveLoop loop(*r.trajectory, scene.goal, o.run.drive, now() - o.run.tracker_latency,
                 first->pose);
  const double dt = 1.0 / o.run.drive.rate_hz;
  double last_sample = -1, last_reply = now();
  int dropouts = 0;
  auto next = Clock::now();
  const long max_ticks = static_cast<long>(
      (r.trajectory->duration() + o.run.drive.settle_limit + 5.0) * o.run.drive.rate_hz);
  for (long k = 0; k < max_ticks; ++k) {
    next += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt));
    std::this_thread::sleep_until(next);
    const double t = now();
    DriveInput in;
    in.t = t;
    if (const auto s = poller.latest(); s && s->t_receive > last_sample) {
      last_sample = s->t_receive;
      if (s->body) {
        in.tracker = s->body->pose;
        // Captured about one latency plus half the request's round trip before it arrived.
        in.tracker_capture_t =
            s->t_receive - o.run.tracker_latency - 0.5e-3 * s->body->round_trip_ms;
      } else if (s->error_kind && !io::is_dropout(*s->error_kind)) {
        in.tracker_garbage = true;
      } else {
        ++dropouts;
      }
    }
    for (const auto& line : link.poll_lines()) {
      (void)line;
      last_reply = t;
    }
    in.last_reply_t = o.legacy ? t : last_reply;  // the thesis' firmware never answers
    const DriveOutput out =
        abort ? DriveOutput{DriveStatus::kAborted, {}, {}, {}, "interrupted (Ctrl-C)"}
              : loop.tick(in);
    const Pose2 est = abort ? r.log.empty() ? start : r.log.back().estimate : out.estimate;
    r.log.push_back({t, Pose2{NAN, NAN, NAN}, est, out.reference, out.command});
    if (out.status != DriveStatus::kRunning) {
      r.status = out.status;
      r.message = out.message;
      break;
    }
    link.send_line(o.legacy
                       ? format_legacy_line(encode_legacy(LegacyConvention::vendor(), out.command))
                       : velocity_command(out.command));
    if (progress && k % 10 == 0) {
      const TrajectoryState ref = r.trajectory->at(t);
      progress(t,
               r.trajectory->path().length() > 0 ? ref.path_position / r.trajectory->path().length()
                                                 : 1.0,
               ref.velocity.linear().norm(),
               (out.estimate.position() - ref.pose.position()).norm());
    }
  }
  // Controlled stop, whatever ended the loop (sent twice against a lost byte).
  for (int i = 0; i < 2; ++i) link.send_line(o.legacy ? "0:1.5708:0.0000" : "S");
  poller.stop();
  finish_metrics(scene, o.run.drive, loop, dropouts, r);
  return r;
}

}  // namespace mecanum
