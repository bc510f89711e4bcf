#pragma once
// Path planners behind one interface (OMPL's split: the problem definition is
// apart from the algorithm).
//
//   ConfigurationSpace space(scene);
//   PlanResult r = plan({&space, start, goal}, {.planner = "rrt-connect", .seed = 7});
//
// Every planner is seeded (same seed, same inputs -> same path unless the wall
// time budget cuts the search) and bounded by iterations and wall time; none
// can loop forever.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/vec2.hpp"
#include "planning/cspace.hpp"

namespace mecanum {

struct PlanningProblem {
  const ConfigurationSpace* space = nullptr;
  Vec2 start, goal;
  /// mm/s: the vehicle's velocity at `start` (a plan from a moving state), and
  /// mm/s^2 the acceleration that changes it (0: none). The exact planner then
  /// charges a path whose first segment goes against that motion the way lost to
  /// brake the opposing part and regain it (2 |v| max(0, -v.d) / a mm for a first
  /// direction d), so that a replan does not flip between two nearly equal
  /// detours round an obstacle each time its picture changes (docs/planning.md).
  /// The sampling planners ignore it (the margin fallback, which runs the exact
  /// planner, does not).
  Vec2 start_velocity{};
  double start_acceleration = 0.0;
};

/// mm: least clearance a path must leave to be driven. The largest tracking
/// error measured at the speed-cap floor (50 mm/s, kSpeedCapFloor in
/// planning/clearance.hpp) was 3.65 mm over 35 runs (7 scenes x 5 seeds);
/// rounded up to 5 mm.
inline constexpr double kTrackingAllowance = 5.0;

struct PlannerOptions {
  std::string planner = "rrt-connect";  ///< rrt | rrt-connect | rrt-star | visibility
  std::uint64_t seed = 1;
  std::size_t max_iterations = 200000;  ///< tree extensions (sampling planners)
  /// s of wall time, every planner; the margin fallback (reduce_margin) has a
  /// budget of its own of the same size, so plan() takes at most about twice this.
  double max_time = 1.0;
  /// mm, extension range; 0: chosen from the scene (default_step()). The
  /// thesis' RRT used 150 mm.
  double step = 0.0;
  double goal_bias = 0.05;  ///< rrt-star: fraction of samples at the goal
  bool smooth = true;       ///< shorten the sampling planners' paths
  /// rrt and rrt-connect with smoothing: independent seeded searches whose
  /// shortcut paths compete; the shortest is tightened and returned. More
  /// attempts let the result escape a bad homotopy class (the wrong side of
  /// an obstacle), which no shortcutting can switch, at one search and one
  /// shortcut pass each. With the default step (step 0) search k uses the
  /// step / 2^k, because a long step can favour the same side in every seed
  /// (docs/planning.md, "Smoothing").
  std::size_t attempts = 3;
  /// Random shortcut attempts after the greedy pass.
  std::size_t smoothing_iterations = 24;
  bool keep_tree = false;  ///< return the tree's edges (for plots)
  /// The exact planner charges a first segment against the start's motion
  /// (PlanningProblem::start_velocity); off: length alone (to compare).
  bool charge_start_motion = true;
  /// When the space's margin leaves no path (or start or goal lie within it):
  /// find the largest margin that does (exact visibility planner) and centre
  /// the path where the passage is narrow (planning/centring.hpp).
  bool reduce_margin = true;
  /// mm of clearance below which the result is kTooNarrow (not to be driven):
  /// the tracking error at the floor speed of segment_speed_caps
  /// (planning/clearance.hpp, kTrackingAllowance; docs/planning.md).
  double allowance = kTrackingAllowance;
};

/// kTooNarrow: a path exists (in `path`) but leaves the vehicle less clearance
/// than the tracking-error allowance; ok() is false so that nobody drives it.
enum class PlanStatus { kOk, kInvalidStart, kInvalidGoal, kNoPath, kInvalidInput, kTooNarrow };

/// A stretch of the path with less clearance than the full margin.
struct NarrowPlace {
  std::size_t first_segment = 0, last_segment = 0;  ///< indices into PlanResult::segment_clearance
  Vec2 where;              ///< point of least clearance (to within 1/64 of its segment)
  double clearance = 0.0;  ///< mm, the least clearance there (exact)
};

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  std::string message;  ///< why, when not ok
  std::string planner;
  std::vector<Vec2> path;       ///< start ... goal; every segment free
  double length = 0.0;          ///< mm, of `path`
  double raw_length = 0.0;      ///< mm, before smoothing
  double optimal_length = 0.0;  ///< exact optimum when known: visibility, or a free straight line
  std::size_t iterations = 0;
  double time_us = 0.0;                     ///< to the first solution
  double smoothing_us = 0.0;                ///< spent smoothing
  double total_time_us = 0.0;               ///< everything (anytime planners use their budget)
  std::vector<std::pair<Vec2, Vec2>> tree;  ///< edges, when keep_tree

  // Clearance of the returned path (ConfigurationSpace::vehicle_clearance:
  // outline to obstacles, centre to the workspace border; exact), filled
  // whenever `path` is.
  double margin = 0.0;                    ///< mm, the margin asked for (the space's)
  double margin_used = 0.0;               ///< mm, the margin the path was planned with
  bool margin_reduced = false;            ///< margin_used < margin: see `narrow`
  double min_clearance = 0.0;             ///< mm, least clearance over the path
  std::vector<double> segment_clearance;  ///< mm, one per segment path[i] -> path[i + 1]
  std::vector<NarrowPlace> narrow;        ///< stretches with clearance < margin
  std::vector<std::string> warnings;      ///< for people: margin 0, margin reduced (where), ...
  [[nodiscard]] bool ok() const { return status == PlanStatus::kOk; }
};

/// Caller-owned termination condition, OMPL's solve(ptc): polled by every
/// search (with the wall-time budget, every 32 steps, so that a clock or an
/// atomic read stays off the hot path); true ends the search as if its budget
/// were spent. Non-owning, like a function_ref: the callable must outlive the
/// call it is handed to (a lambda written in the call expression does). An
/// empty condition never fires. Constructing one never allocates.
class TerminationCondition {
 public:
  TerminationCondition() = default;
  template <class F,
            class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, TerminationCondition>>>
  TerminationCondition(F&& f)  // NOLINT(google-explicit-constructor): used like OMPL's ptc
      : ctx_(const_cast<void*>(static_cast<const void*>(&f))), fn_([](void* c) {
          return static_cast<bool>((*static_cast<std::remove_reference_t<F>*>(c))());
        }) {}
  /// Fires once `flag` is true (set from another thread, e.g. a replanning worker).
  static TerminationCondition from_flag(const std::atomic<bool>& flag) {
    TerminationCondition t;
    t.ctx_ = const_cast<void*>(static_cast<const void*>(&flag));
    t.fn_ = [](void* c) {
      return static_cast<const std::atomic<bool>*>(c)->load(std::memory_order_relaxed);
    };
    return t;
  }
  [[nodiscard]] bool operator()() const { return fn_ != nullptr && fn_(ctx_); }

 private:
  void* ctx_ = nullptr;
  bool (*fn_)(void*) = nullptr;
};

class Planner {
 public:
  virtual ~Planner() = default;
  [[nodiscard]] virtual std::string_view name() const = 0;
  /// Start and goal are already known to be free and not to see each other
  /// (plan() answers the straight line itself); `out` gets kOk with a path,
  /// or kNoPath with a message. `out.path` is overwritten in place (its
  /// capacity is reused). A planner object keeps its trees and scratch
  /// buffers between calls, so that repeated solves do not allocate once the
  /// buffers have grown; one object must not be used by two threads at once.
  virtual void solve(const PlanningProblem& problem, const PlannerOptions& options,
                     const TerminationCondition& stop, PlanResult& out) = 0;
};

/// The planner of that name, or nullptr.
std::unique_ptr<Planner> make_planner(std::string_view name);
/// Names accepted by make_planner.
std::vector<std::string> planner_names();

/// The extension range (mm) used when PlannerOptions::step is 0: a fraction
/// of the workspace's diagonal, but no longer than ~10 x the narrowest gap
/// between obstacles' inflated discs it could jump over, see docs/planning.md.
/// Pure function of the space.
double default_step(const ConfigurationSpace& space);

/// A reusable planning object: the four planners, the smoother and the
/// result's buffers live here, so that a second and later plan() through
/// the same object allocates nothing on the usual path (full margin kept, no
/// warning, no failure message); the margin reduction and the messages still
/// allocate. Not thread-safe: one per worker.
class PlanContext {
 public:
  PlanContext();
  ~PlanContext();
  PlanContext(PlanContext&&) noexcept;
  PlanContext& operator=(PlanContext&&) noexcept;
  /// plan() into `out` (overwritten; its vectors' capacity is reused).
  void plan(const PlanningProblem& problem, const PlannerOptions& options, PlanResult& out,
            const TerminationCondition& stop = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Validates start and goal, runs the planner, smooths (sampling planners);
/// falls back to a reduced, centred margin (options.reduce_margin); fills the
/// clearance fields and refuses (kTooNarrow) paths below options.allowance.
/// Runs through a PlanContext kept per thread (the result is a new value);
/// `stop` cancels it from outside. Not reentrant on one thread: `stop` must
/// not call plan() itself.
PlanResult plan(const PlanningProblem& problem, const PlannerOptions& options,
                const TerminationCondition& stop = {});

/// Sum of segment lengths.
double path_length(const std::vector<Vec2>& path);

}  // namespace mecanum
