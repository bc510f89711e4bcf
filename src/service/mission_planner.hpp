#pragma once
// Plans one mission leg: a collision-free path from the start state through
// the via points to the goal, and the time-optimal trajectory along it that
// starts with the start state's velocity. Pure: same job, same outcome.

#include <optional>

#include "kinematics/mecanum.hpp"
#include "planning/cspace.hpp"
#include "planning/planner.hpp"
#include "planning/scene.hpp"
#include "service/plan_executor.hpp"

namespace mecanum::service {

/// The share of the wheels' surface speed limit a plan from rest (and a turn of the
/// heading at rest) may ask for: the rest is the feedback's.
inline constexpr double kPlannedWheelShare = 0.9;

struct MissionPlanner {
  const Scene* scene = nullptr;
  const ConfigurationSpace* space = nullptr;  ///< with the safety margin (planning)
  /// What the turn out of a moving state (the lead-in, which no planner saw)
  /// must stay inside: obstacles inflated by the vehicle radius plus half the margin.
  const ConfigurationSpace* lead_in_space = nullptr;
  /// What the rest of the trajectory's geometry (the blends of the planned
  /// path) must stay inside: the radius plus the tracking allowance.
  const ConfigurationSpace* drive_space = nullptr;
  PlannerOptions options;
  /// The wheels a plan from rest must stay within (their surface speed limit):
  /// the scene's limits hold per axis, the wheels share one limit between them.
  /// None: the scene's limits only (the thesis' baseline plans as it did).
  std::optional<MecanumConfig> wheels{};

  PlanOutcome operator()(const PlanJob& job, const TerminationCondition& stop = {}) const;
};

/// Sampling check of a trajectory's geometry (every `step` mm of path): the
/// lead-in against `lead_in`, the rest against `rest`; empty when free, else
/// where it is not.
std::string trajectory_collision(const Trajectory& traj, const ConfigurationSpace& lead_in,
                                 const ConfigurationSpace& rest, double step = 5.0);

}  // namespace mecanum::service
