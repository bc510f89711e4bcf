// Closed loop through the lockstep world (firmware core, motors, slip, radio
// link) and the DriveLoop, with the start pose acquired from the tracker and
// a reflection injected into the tracker model: a consistent offset of 80 or
// 150 mm for 0.1, 0.3 or 1 s while the vehicle cruises. The TRUE vehicle pose
// must stay on its reference: the reflection is not followed.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>

#include "control/pose_acquisition.hpp"
#include "runtime/drive_loop.hpp"
#include "runtime/vehicle_command.hpp"
#include "sim/lockstep_world.hpp"
#include "sim/tracker_model.hpp"

using namespace mecanum;

namespace {

struct Outcome {
  DriveStatus status = DriveStatus::kAborted;
  std::string message;
  EstimatorStatus estimator_at_end = EstimatorStatus::kUninitialised;
  double worst_mm = 0;  ///< largest true distance from the reference while running, after 1 s
  double start_error_mm = 0;
  double end_t = 0;
};

/// Drives 2 m at 200 mm/s; the reflection `offset` covers captures in [onset, onset + length) s.
Outcome drive(std::uint64_t seed, double onset, double length, Vec2 offset) {
  Outcome o;
  Scene scene;
  scene.workspace = {-1500, 1500, -1000, 1000};
  scene.vehicle_radius = 275;
  scene.start = {-1000, -100, 0.0};
  scene.goal = {1000, 100, 0.3};
  sim::WorldConfig cfg;  // the default noise model: slip, link latency, tracker noise
  cfg.seed = seed;
  sim::LockstepWorld world(scene, cfg);
  // Our own tracker on the world's true pose, to inject the reflection; the
  // drive sees only its samples.
  sim::TrackerModel tracker(cfg.tracker, cfg.mount, seed * 7919);
  auto advance = [&](double seconds) {
    for (long i = std::lround(seconds / cfg.vehicle.physics_dt); i > 0; --i) {
      world.advance(cfg.vehicle.physics_dt);
      tracker.observe(world.now(), world.vehicle().pose());
    }
  };
  double last_capture = -1;
  auto fresh = [&]() -> std::optional<sim::TrackerSample> {
    const auto s = tracker.latest(world.now());
    if (!s || s->t_capture <= last_capture) return std::nullopt;
    last_capture = s->t_capture;
    return s;
  };
  // Start-up: the start pose from agreeing samples (not from the simulator's truth).
  PoseAcquisition acquisition;
  std::optional<Acquisition> start;
  for (int k = 0; k < 200 && !start; ++k) {
    advance(0.01);
    if (const auto s = fresh(); s && s->found) acquisition.add(s->t_capture, s->body);
    if (const Acquisition a = acquisition.result(world.now()); a.ready()) start = a;
  }
  if (!start) {
    o.message = "no start pose";
    return o;
  }
  o.start_error_mm = (start->pose.position() - world.vehicle().pose().position()).norm();
  auto traj = plan_trajectory({start->pose, {}, scene.goal, scene.limits});
  if (!traj) {
    o.message = traj.error();
    return o;
  }
  const double t0 = world.now();
  tracker.set_offset(t0 + onset, t0 + onset + length, offset);
  DriveConfig dc;
  DriveLoop loop(*traj, scene.goal, dc, start->t - t0, start->pose);
  const double dt = 1.0 / dc.rate_hz;
  double last_reply = 0;
  for (long k = 0; k < static_cast<long>((traj->duration() + 6.0) / dt); ++k) {
    const double t = world.now() - t0;
    DriveInput in;
    in.t = t;
    in.last_reply_t = last_reply;
    if (const auto s = fresh(); s && s->found) {
      in.tracker = s->body;
      in.tracker_capture_t = s->t_capture - t0;
    }
    const DriveOutput out = loop.tick(in);
    o.end_t = t;
    if (out.status != DriveStatus::kRunning) {
      o.status = out.status;
      o.message = out.message;
      o.estimator_at_end = loop.estimator().status(t);
      break;
    }
    if (t > 1.0)
      o.worst_mm = std::max(o.worst_mm,
                            (world.vehicle().pose().position() - out.reference.position()).norm());
    world.host_write(velocity_command(out.command) + "\n");
    advance(dt);
    if (!world.host_read().empty()) last_reply = world.now() - t0;
  }
  return o;
}

}  // namespace

TEST(ClosedLoopReflection, TheTrueVehicleStaysOnItsReference) {
  const EstimatorConfig ecfg;
  for (std::uint64_t seed : {1, 2})
    for (double size : {80.0, 150.0})
      for (double onset : {3.0, 5.505})
        for (double length : {0.1, 0.3, 1.0}) {
          const Outcome o = drive(seed, onset, length, {size * 0.6, size * 0.8});
          const std::string what = "seed " + std::to_string(seed) + " +" +
                                   std::to_string(static_cast<int>(size)) + " mm at " +
                                   std::to_string(onset) + " s for " + std::to_string(length) +
                                   " s: " + o.message;
          EXPECT_LT(o.start_error_mm, 3.0) << what;
          EXPECT_LT(o.worst_mm, 10.0) << what;
          if (length < ecfg.bridge_time - 0.05) {
            // Bridged on the wheels: the drive goes on to the goal.
            EXPECT_EQ(o.status, DriveStatus::kReached) << what;
          } else if (length > ecfg.bridge_time + 0.05) {
            // Longer than the bridge: a controlled stop, and the estimator says why.
            EXPECT_EQ(o.status, DriveStatus::kPoseLost) << what;
            EXPECT_EQ(o.estimator_at_end, EstimatorStatus::kDisagreement) << what;
            EXPECT_NEAR(o.end_t, onset + ecfg.bridge_time, 0.05) << what;
          } else {
            EXPECT_TRUE(o.status == DriveStatus::kReached || o.status == DriveStatus::kPoseLost)
                << what;
          }
        }
}

TEST(ClosedLoopReflection, WithoutAReflectionTheDriveReachesTheGoal) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const Outcome o = drive(seed, 0, 0, {});
    EXPECT_EQ(o.status, DriveStatus::kReached) << seed << ": " << o.message;
    EXPECT_LT(o.worst_mm, 10.0) << seed;
    EXPECT_LT(o.start_error_mm, 3.0) << seed;
  }
}
