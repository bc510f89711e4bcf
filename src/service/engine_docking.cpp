// The end of a mission: the reference has ended at the goal, the vehicle docks
// (control/docking.hpp) until the 95 % / 99.7 % bound of its pose error is inside the
// mission's tolerances, or its timeout ends the mission with not_settled.
// Kept apart from engine.cpp: everything that happens after the last
// trajectory sample lives here.
#include <cmath>

#include <fmt/format.h>

#include "core/angle.hpp"
#include "service/engine.hpp"

namespace mecanum::service {

void MissionEngine::remember(std::deque<StampedPose>& recent, double t, const Pose2& pose,
                             double span) {
  recent.push_back({t, pose});
  while (!recent.empty() && (recent.front().t < t - span || recent.size() > 200))
    recent.pop_front();
}

void MissionEngine::docking_sample(double t_capture, const Pose2& vehicle) {
  if (docking_)
    docking_->sample(t_capture, vehicle);
  else
    remember(recent_samples_, t_capture, vehicle, cfg_.docking.approach);
}

void MissionEngine::docking_odometry(double t, const io::StatusReport& report) {
  // The counts, not the report's pose: its heading has whole milliradians
  // (control/count_odometry.hpp).
  if (!count_odometry_) count_odometry_.emplace(cfg_.kinematics);
  const Pose2 odom = count_odometry_->update(report.counts, report.odometry);
  if (docking_)
    docking_->odometry(t, odom);
  else
    remember(recent_odometry_, t, odom, cfg_.docking.approach + 0.2);  // one reading before
}

Twist2 MissionEngine::at_goal(double t) {
  MissionInfo& m = *mission_;
  if (!controller_->docks()) {
    // Without docking (the thesis' controller): hold the goal with the
    // controller until the estimate is inside the tolerances by a margin.
    const Pose2 est = estimator_.pose_at(t);
    const bool inside = (est.position() - m.goal.position()).norm() <=
                            m.position_tolerance_mm - cfg_.goal_margin_position &&
                        std::abs(angle_diff(est.phi, m.goal.phi)) <=
                            m.heading_tolerance_rad - cfg_.goal_margin_heading;
    if (inside) {
      end_mission(MissionStatus::kReached, "reached", t);
      mode_ = Mode::kIdle;
      ref_.reset();
      return {};
    }
    if (t > ref_->end() + cfg_.settle_limit) {
      raise(FaultCode::kNotSettled,
            fmt::format("the goal tolerance ({} mm, {} rad) was not reached within {} s",
                        m.position_tolerance_mm, m.heading_tolerance_rad, cfg_.settle_limit),
            t);
      return {};
    }
    return follow(t, ref_->at(t));
  }
  if (!docking_) {
    DockingConfig dc = cfg_.docking;
    dc.position_tolerance = m.position_tolerance_mm;
    dc.heading_tolerance = m.heading_tolerance_rad;
    docking_.emplace(dc, m.goal, t);
    for (const StampedPose& o : recent_odometry_) docking_->odometry(o.t, o.pose);
    for (const StampedPose& s : recent_samples_) docking_->sample(s.t, s.pose);
    recent_odometry_.clear();
    recent_samples_.clear();
    controller_->reset();
    event(fmt::format("mission {}: docking (tolerance {:.2f} mm, {:.4f} rad; bounds 95 % / 99.7 %)",
                      m.id, dc.position_tolerance, dc.heading_tolerance),
          t);
  }
  const Twist2 cmd = docking_->tick(t);
  const DockingEstimate& e = docking_->estimate();
  m.docking = docking_phase_name(docking_->phase());
  m.docking_bound_mm = e.position_bound;
  m.docking_bound_rad = e.heading_bound;
  m.docking_samples = e.samples;
  m.docking_moves = e.moves;
  if (docking_->phase() == Docking::Phase::kDocked) {
    event(fmt::format(
              "mission {}: docked: within {:.2f} mm (95 %) / {:.4f} rad (99.7 %) ({} samples, {} "
              "corrections)",
              m.id, e.position_bound, e.heading_bound, e.samples, e.moves),
          t);
    end_mission(MissionStatus::kReached, "reached", t);
    mode_ = Mode::kIdle;
    ref_.reset();
    return {};
  }
  if (docking_->phase() == Docking::Phase::kTimedOut) {
    const double timeout = docking_->config().timeout;
    raise(FaultCode::kNotSettled,
          fmt::format("docking timed out after {} s: the bound {:.2f} mm / {:.4f} rad is not "
                      "inside the tolerance {} mm / {} rad ({} samples, {} corrections)",
                      timeout, e.position_bound, e.heading_bound, m.position_tolerance_mm,
                      m.heading_tolerance_rad, e.samples, e.moves),
          t);
    return {};
  }
  return cmd;
}

}  // namespace mecanum::service
