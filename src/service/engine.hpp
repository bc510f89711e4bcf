#pragma once
// The mission engine: one state machine that owns the vehicle.
//
//   idle ──submit──► moving ──pause──► paused ──resume──► moving ──goal──► idle
//                       │                 │
//                       └──cancel──► stopping ──at rest──► idle
//   any ──fault──► fault (controlled stop)      any ──estop──► estop ('!' sent)
//   fault, estop ──unlock──► idle               (never by itself)
//
// Each tick it takes what the hardware said (tracker answer, bytes from the
// vehicle), estimates the pose, follows the current reference with the pose
// controller, decides about faults and missions, and returns the bytes for
// the vehicle. No clock, no threads, no I/O: time is an argument, so the
// simulated lab, the real lab and the tests drive the very same decisions.
//
// Replanning while moving: the new trajectory starts from the *reference*
// state a short horizon ahead (position, velocity), so the reference stays
// continuous in velocity; the loop follows the old reference until then.
// Planning runs on a PlanExecutor (inline in simulation, a worker thread in
// the lab) and never blocks the tick.

#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "control/count_odometry.hpp"
#include "control/docking.hpp"
#include "control/estimator.hpp"
#include "control/marker_mount.hpp"
#include "control/pose_acquisition.hpp"
#include "control/pose_controller.hpp"
#include "control/tracking_controller.hpp"
#include "io/vehicle_link.hpp"
#include "kinematics/mecanum.hpp"
#include "planning/cspace.hpp"
#include "planning/planner.hpp"
#include "planning/scene.hpp"
#include "safety/detected_obstacles.hpp"
#include "safety/heading_sweep.hpp"
#include "safety/obstacle_layer.hpp"
#include "safety/pose_history.hpp"
#include "safety/safety_field.hpp"
#include "service/mission_planner.hpp"
#include "service/plan_executor.hpp"
#include "service/state.hpp"
#include "service/vehicle_backend.hpp"
#include "trajectory/trajectory.hpp"

namespace mecanum::service {

struct EngineConfig {
  double rate_hz = 100.0;
  /// Designed from the identified plant (docs/control.md "The loop's gains from
  /// the plant": delay ~25 ms, wheel lag ~62 ms, estimator ~15 ms): kp 5/s,
  /// ki 5/s^2 cross over at 4.9 rad/s with 50 deg of phase margin, the
  /// feed-forward 0.10 s ahead. Measured over the shipped scenes x seeds 1-5
  /// (scripts/sweep-gains.sh) against the previous 3 / 3 / 0.08 s: RMS tracking
  /// 1.36 -> 0.97 mm, worst max 4.82 -> 3.11 mm.
  PoseControllerGains gains{5.0, 3.0};
  MecanumConfig kinematics = MecanumConfig::nexus_vendor();
  MarkerMount mount;
  EstimatorConfig estimator;
  PlannerOptions planner = [] {
    PlannerOptions p;
    p.planner = "visibility";  // the optimum, deterministic
    return p;
  }();
  double tracker_latency = 0.020;  ///< s between capture and availability (assumed)
  double max_deviation = 100.0;    ///< mm from the reference before a controlled stop
  /// At the goal the vehicle docks (control/docking.hpp): the mission is
  /// reached when the 95 % (position) / 99.7 % (heading) bound of the pose error, estimated from
  /// tracker samples averaged at rest, is inside these (a mission may bring its own).
  double position_tolerance = 0.8;   ///< mm at the goal
  double heading_tolerance = 0.002;  ///< rad at the goal
  /// Docking's statistics and correction moves; its timeout ends the mission
  /// with the fault not_settled (tolerances come from the fields above).
  DockingConfig docking;
  /// The trajectory follower (control/tracking_controller.hpp): "ours" (the
  /// gains above, docking at the goal) or "thesis" (its P loop at 10 Hz with
  /// its frame error, its trapezoids with a stop at every via point, holding
  /// the goal instead of docking). Anything else is refused by the front ends.
  std::string controller = "ours";
  ThesisGains thesis;
  /// Controllers without docking (the thesis' baseline): the estimate must be
  /// this much inside these tolerances before a mission counts as reached.
  double goal_margin_position = 2.0, goal_margin_heading = 0.003;
  double settle_limit = 5.0;  ///< s after the reference ends to reach the tolerance (no docking)
  double feedforward_lead = 0.10;   ///< s: feed-forward taken ahead (delay + wheel lag)
  double ki = 5.0;                  ///< 1/s^2, integral on the position error while moving (slip)
  double integral_limit = 20.0;     ///< mm*s: at most ki * 20 = 100 mm/s of correction
  double turn_lag = 0.10;           ///< s: a turning vehicle's commands in the frame it has then
  double handover = 0.05;           ///< s ahead at which a replanned trajectory takes over
  double first_pose_timeout = 3.0;  ///< s to find the vehicle at start-up
  double version_timeout = 2.0;     ///< s for the firmware to answer $I at start-up
  int start_samples = 5;            ///< agreeing tracker samples that make the first pose
  io::VehicleLinkConfig link;
  /// s from the firmware writing a status report to its arrival: the report's
  /// ~90 characters at 57600 baud (16 ms), the radio one way, the service's
  /// polling. Identified in the simulated lab (`mecanum identify`: round trip
  /// 80-82 ms less the 25 ms from command to body, docs/control.md); 20 ms
  /// stamped odometry ~35 ms late, which biased docking's heading (DockingService
  /// sweep: 3 of 6 repetitions above 0.002 rad at 20 ms, 1 of 6 at 50, 0 of 24 at 55).
  double link_latency = 0.055;
  double telemetry_period = 0.1;    ///< s between status requests ('?'); 0 = none
  std::size_t history_limit = 100;  ///< ended missions kept
  // Obstacle safety (docs/safety.md).
  safety::ObstacleLayerConfig obstacle_layer;
  safety::SafetyFieldConfig fields;
  /// The layer's points as the planner's temporary obstacles (detected_obstacles.hpp).
  safety::DetectedObstacleConfig detected;
  /// The reference heading's swing across the blind sectors while driving,
  /// with sonars reporting (docs/safety.md "Blind sectors").
  safety::HeadingSweepConfig heading_sweep;
  /// s an obstacle must stay in the way after a protective stop before the
  /// mission is replanned around it (a person walking past needs no detour).
  double obstacle_replan_delay = 1.0;
  /// s instead after a stop that a newly seen object was among the reasons for
  /// (SafetyAssessment::new_object; counted from the stop, or from the latest hold at
  /// rest since): first seen on the way, a person crossing it at 0.4 m/s needs ~2.4 s to
  /// clear the vehicle's width (their 400 mm and the corridor's 670 mm); after 1 s the
  /// plan from rest went around where they walked on and met them again, and the trail
  /// they left in a blind sector was planned around too (docs/safety.md "A person crossing
  /// after a new-object stop": lockstep, 29 scenes x 64 seeds, late 120 -> 70).
  double new_object_replan_delay = 2.0;
  /// The interrupted path is resumed no earlier either (a person who steps towards the way
  /// walks on in a blind sector of the cones at rest: the way looked clear after 0.5-1 s and
  /// the vehicle resumed into them). Off: resumed as soon as it looks clear (tests compare).
  bool resume_after_new_object_delay = true;
  /// A resume from rest whose way starts in a blind sector (outside every live cone) while
  /// something detected lies within look_reach of the outline looks first: the heading turns at
  /// rest (at most look_max_turn) so that the nearest live cone looks along the way, and the way
  /// is judged again turn_lead after the turn (a sonar round and the report's latency). At rest
  /// the swing is none, and the blind-sector rule lets a start go at up to ~150 mm/s (what stops
  /// within blind_sensed_distance): a box's face 16 mm ahead, in the gap between the front and
  /// the right cone, was resumed into (box-late-left seed 40). Off: resumed unseen (tests compare).
  bool look_before_resuming = true;
  double look_reach = 700.0;                    ///< mm beyond the outline
  double look_max_turn = std::numbers::pi / 4;  ///< rad
  double obstacle_retry_period = 0.5;           ///< s between tries while blocked (bounded rate)
  /// At rest, a tracked obstacle moving towards the vehicle that will pass
  /// within this (mm beyond the vehicle's radius: the fields' lateral margin +
  /// a person's radius + the track's error) during the next horizon (s: the
  /// time to start, brake and be at rest again at the scene's limits) holds
  /// the vehicle where it is (docs/safety.md "Closing speed").
  double approach_hold_distance = 400.0;
  double approach_hold_horizon = 3.0;
  /// s: while moving, a tracked obstacle that will pass within
  /// approach_hold_distance during this time stops the vehicle (the time to
  /// rest, 0.78 s from 200 mm/s, and as much again for the track's error).
  double approach_stop_horizon = 1.5;
  /// A mover out of view holds the vehicle at rest until its far side, extrapolated
  /// from its last moving state, has passed at its fastest velocity seen and at this
  /// share of it too: that velocity may be too fast (a trolley at 200 mm/s read
  /// 299 mm/s and was extrapolated past a vehicle it then hit; docs/safety.md
  /// "Obstacles out of view"). 0: the fastest only.
  double out_of_view_slow_share = 0.5;
  /// mm either side of a moving obstacle's track that a detour keeps clear of
  /// along its predicted way (the echo gives its near surface, not its width).
  double track_half_width = 200.0;
  /// Plans keep clear of the layer's points that aged out unseen too (ObstacleLayer::unseen):
  /// a box's corner that no cone has looked at since is still there.
  bool plan_around_unseen = true;
  /// mm beyond the vehicle's edge within which they count: beside the vehicle, where it may
  /// turn into them before a cone looks again (the stopping distance at 200 mm/s is 336 mm).
  /// Farther ones are the arcs' ends beyond a box's faces as often as its corners, and kept
  /// detours wide (unseen box b1, `mecanum sim`: 16 -> 7 of 16 within the time bound with all).
  double unseen_reach = 425.0;
  /// A newly seen echo within known_object_distance (mm) of an echo at least
  /// known_object_age (s) older belongs to a known object (a box's side seen
  /// by the side sensor after the front one): no walker is assumed there.
  double known_object_age = 0.5;
  double known_object_distance = 300.0;
  /// mm beyond the vehicle's radius: a layer point this near at rest is
  /// something touching the vehicle (the fields stop >= 100 mm before points).
  double touch_distance = 30.0;
  /// s a touch may last before the vehicle backs away from it (back_off, where a sonar sees
  /// the way free and nothing moves near): an obstacle passing over the vehicle has gone by
  /// then (a person at 0.3 m/s crosses the 550 mm disc and its own 400 mm in ~3 s), a box
  /// standing against it stays for ever (`dynamic/box-late`: "blocked: an obstacle touches
  /// the vehicle" after 30 s in 2 of 48 lockstep seeds).
  double touch_wait = 3.0;
  /// mm/s: the fastest correction (beyond the braking reference's velocity) of a vehicle
  /// braking for a hold or a pause, and held at rest afterwards. What holds it may walk into
  /// it, and a vehicle moving faster than 20 mm/s (its wheels' slip included) in contact
  /// counts as having hit it; the overshoot of a stop, a few mm, was pulled back at the
  /// controller's gain (~25 mm/s). 6: with the wheels' lag and slip the true vehicle stays
  /// below 10 mm/s, what the tests call at rest (10 gave 10.002 once, the held crossing 13.6).
  double hold_correction_speed = 6.0;
  double obstacle_plan_time = 0.05;  ///< s: the deadline of a replan around detected obstacles
  double slow_replan_period = 0.5;   ///< s between speed changes for the warning field
  /// s from the first protective stop without progress (progress_distance) until the
  /// mission fails "blocked" at rest, while the stops follow each other within twice
  /// this time; 0 = never.
  double blocked_timeout = 60.0;
  /// s a mission may run (time paused by the operator not counted) before it fails
  /// "timed out" after a controlled stop: whatever its way does (a detour that never
  /// arrives, a way that keeps being blocked and freed), no mission drives for ever.
  /// 0: no bound (the service's: an operator watches and cancels; `mecanum sim` and
  /// `mecanum run` set one, --time-limit).
  double mission_time_limit = 0.0;
  /// mm nearer the mission's next target (its next via point, else the goal; a straight
  /// line) than at the first stop that count as progress (a stop there restarts the
  /// blocked timeout; so does a via point passed).
  double progress_distance = 500.0;
  /// s of a plan from rest around detected obstacles that is checked against
  /// the protective field before it is taken (stopped_by_the_field).
  double field_check_horizon = 3.0;
  /// mm/s: the speed of a back-off away from detected points (back_off).
  double back_off_speed = 100.0;
  /// mm: the longest back-off; farther is a detour for the planner.
  double back_off_max = 300.0;
  /// mm: no back-off while a moving track is this near (it may be what the
  /// points are; the hold lets it pass).
  double back_off_track_distance = 1500.0;
  /// s: a plan that starts while the heading still turns (turn_towards_a_seeing_sonar)
  /// starts this much after its way would first be seen all along: the vehicle's heading
  /// lags the reference's turn (wheel lag, loop; 0.2 s was too little: the tick's field
  /// stopped it "sonar dead" at the sector's edge).
  double turn_lead = 0.5;
};

struct MissionRequest {
  Pose2 goal;
  std::vector<Vec2> via;
  /// Optional speed cap (mm/s) per leg start -> via[0] -> ... -> goal: empty = none, else
  /// via.size() + 1 entries, each > 0 or 0 = no cap on that leg (e.g. VDA 5050's edge maxSpeed).
  std::vector<double> leg_speed{};
  /// Optional bound (mm) per via point of how far the vehicle may pass it: empty = none, else
  /// via.size() entries, each > 0 or 0 = the scene's blend_tolerance (e.g. VDA 5050's
  /// allowedDeviationXY of a node passed at speed). The corner's blend keeps within it less the
  /// tracking allowance; the lower of it and blend_tolerance holds.
  std::vector<double> via_deviation{};
  /// The mission's own goal tolerances (e.g. VDA 5050 allowedDeviationXY/Theta);
  /// unset: EngineConfig's.
  std::optional<double> position_tolerance{}, heading_tolerance{};
};

/// The answer to a command: accepted, or why not (front ends map kind to a status code).
struct CommandResult {
  enum class Kind { kOk, kInvalid, kConflict, kUnavailable };
  Kind kind = Kind::kOk;
  std::string field;    ///< the offending field of a request ("goal.x", "via[2]")
  std::string message;  ///< why
  Mode mode = Mode::kIdle;
  std::uint64_t mission_id = 0;
  [[nodiscard]] bool ok() const { return kind == Kind::kOk; }
};

struct TickInput {
  double t = 0;
  std::optional<TrackerReading> tracker;
  std::string link_bytes;
  bool link_connected = true;
};

/// One line of the session log.
struct TickRecord {
  double t = 0;
  Mode mode = Mode::kIdle;
  std::uint64_t mission = 0;
  Pose2 estimate, reference;
  Twist2 command;  ///< vehicle frame
  bool have_pose = false;
  // Obstacle safety (cumulative counters: the report takes the last).
  SafetyMode safety = SafetyMode::kClear;
  std::array<double, 4> sonar_range{NAN, NAN, NAN, NAN};  ///< mm per scene sonar; NaN: none
  int protective_stops = 0, slowdowns = 0, obstacle_replans = 0;
  double blocked_s = 0;
};

class MissionEngine {
 public:
  /// inline_planning: plan within the tick (a simulated clock stands still
  /// meanwhile); else on a worker thread, never blocking the tick.
  MissionEngine(const Scene& scene, const EngineConfig& cfg, bool inline_planning);

  /// One control period: returns the bytes for the vehicle.
  std::string tick(const TickInput& in);

  CommandResult submit(const MissionRequest& req, double t);
  CommandResult pause(double t);
  CommandResult resume(double t);
  CommandResult cancel(double t);
  CommandResult estop(double t);
  CommandResult unlock(double t);
  /// Replaces the operator's virtual obstacles (at most kMaxVirtualObstacles):
  /// planned around from now on like the scene's own. If the remaining path
  /// of the current mission now collides, it is replanned at once from the
  /// moving reference (a handover ahead); no path: a controlled stop along
  /// the path and the mission fails. Refused (nothing changes) when an
  /// obstacle is malformed or covers the vehicle.
  CommandResult set_virtual_obstacles(const std::vector<Obstacle>& obstacles, double t);
  [[nodiscard]] const std::vector<Obstacle>& virtual_obstacles() const {
    return *world_->virtual_obstacles;
  }
  static constexpr std::size_t kMaxVirtualObstacles = 64;
  static constexpr std::size_t kMaxPolygonPoints = 64;
  /// Shutting down: a controlled stop along the path, the mission cancelled.
  void begin_shutdown(double t);
  /// The bytes that leave the vehicle commanded to stop (the loop's last words).
  std::string final_stop(double t) { return link_.stop(t); }

  /// Start-up: the first pose is known and the firmware answered.
  [[nodiscard]] bool ready() const { return ready_; }
  /// A plan is out (on the worker, or not yet taken up by a tick).
  [[nodiscard]] bool planning() const { return plan_ticket_ != 0; }
  /// Why not ready yet (start-up), for messages.
  [[nodiscard]] std::string startup_status(double t) const;
  /// The vehicle is commanded to rest and the reference has ended.
  [[nodiscard]] bool at_rest() const;
  [[nodiscard]] const ServiceState& state() const { return state_; }
  [[nodiscard]] const std::deque<MissionInfo>& history() const { return history_; }
  [[nodiscard]] const TickRecord& last_record() const { return record_; }
  [[nodiscard]] const Scene& scene() const { return scene_; }
  [[nodiscard]] const Estimator& estimator() const { return estimator_; }
  [[nodiscard]] const io::VehicleLink& link() const { return link_; }

 private:
  struct ActiveReference {
    Trajectory traj;
    double t0 = 0;  ///< service time of traj's t = 0
    [[nodiscard]] TrajectoryState at(double t) const { return traj.at(t - t0); }
    [[nodiscard]] double end() const { return t0 + traj.duration(); }
  };
  enum class After { kNothing, kResume, kReplan };

  void tracker_input(const TickInput& in);
  void check_faults(double t);
  void apply_plan(double t);
  void request_plan(double t, const TrajectoryState& from, double handover_t, double speed_cap = 0,
                    double max_time = 0);
  Twist2 follow(double t, const TrajectoryState& ref);
  /// The command with its correction beyond the reference's feed-forward limited to
  /// hold_correction_speed (braking for a hold or a pause, and at rest after it).
  [[nodiscard]] Twist2 gentle_correction(double t, Twist2 cmd) const;
  /// Braked to rest and kept there: by the obstacle protection or a pause.
  [[nodiscard]] bool held_at_rest(double t) const;
  /// At the goal, the reference ended: docking's command, and the mission's end
  /// (engine_docking.cpp).
  Twist2 at_goal(double t);
  /// Tracker samples and odometry for docking while it runs.
  void docking_sample(double t_capture, const Pose2& vehicle);
  void docking_odometry(double t, const io::StatusReport& report);
  std::optional<Docking> docking_;
  std::optional<CountOdometry> count_odometry_;  ///< docking's fine odometry (from the counts)
  /// The last DockingConfig::approach s of samples and odometry before docking
  /// begins (bounded), handed to it when it does: the reference's slow end counts.
  struct StampedPose {
    double t;
    Pose2 pose;
  };
  std::deque<StampedPose> recent_samples_, recent_odometry_;
  /// Keeps the last `span` s (and at most 200 entries: 2 s of samples).
  static void remember(std::deque<StampedPose>& recent, double t, const Pose2& pose, double span);
  void end_mission(MissionStatus status, const std::string& reason, double t);
  /// Ends the mission (`status`, `reason`) and brings the vehicle to rest along its path:
  /// a cancel, a time-out.
  void stop_mission(MissionStatus status, const std::string& reason, double t);
  /// The mission's time bound (EngineConfig::mission_time_limit), counted per tick.
  void check_mission_time(double t);
  void raise(FaultCode code, const std::string& message, double t);
  static FaultCode fault_code_of(const io::LinkFault& f);
  void hold_here(double t);
  /// `brake_a` > the scene's limits.a: a protective stop's harder braking.
  void stop_along_path(double t, double brake_a = 0.0);
  void publish(double t, const Twist2& command);
  void event(const std::string& text, double t);
  /// The offending field and why, or two empty strings.
  [[nodiscard]] std::pair<std::string, std::string> validate(const MissionRequest& req) const;
  void start_resume(double t);
  std::string telemetry_request(double t);
  [[nodiscard]] CommandResult result(CommandResult::Kind k, std::string message,
                                     std::string field = {}) const;

  /// What plan jobs plan in: the scene with the virtual obstacles and its
  /// spaces. Immutable once built; a change builds a new one and swaps the
  /// pointer, so a planner running on the worker keeps the snapshot it took.
  struct PlanWorld {
    PlanWorld(const Scene& base, const std::vector<Obstacle>& extra,
              const std::vector<Obstacle>& detected, const PlannerOptions& o,
              const std::optional<MecanumConfig>& wheels);
    PlanWorld(const PlanWorld&) = delete;
    PlanWorld& operator=(const PlanWorld&) = delete;
    Scene scene;
    std::shared_ptr<const std::vector<Obstacle>> virtual_obstacles;
    std::vector<Obstacle> detected;  ///< the sonars' obstacles this world was built with
    ConfigurationSpace space, lead_in, drive;
    MissionPlanner planner;  ///< points into this object
  };
  /// The world a plan job starts with (any thread).
  [[nodiscard]] std::shared_ptr<const PlanWorld> plan_world() const;
  /// The wheels plans from rest must fit (none for the thesis' baseline, which plans as it did).
  [[nodiscard]] std::optional<MecanumConfig> plan_wheels() const {
    if (cfg_.controller == "thesis") return std::nullopt;
    return cfg_.kinematics;
  }
  /// Field and why, or two empty strings.
  [[nodiscard]] std::pair<std::string, std::string> validate_obstacles(
      const std::vector<Obstacle>& obstacles, double t) const;
  /// Where the rest of the path of `traj` beyond `from_s` mm is not free in
  /// `space` (empty: free).
  [[nodiscard]] static std::string remaining_collision(const Trajectory& traj, double from_s,
                                                       const ConfigurationSpace& space);
  /// A pending or current plan was made without the newest obstacles: ask again.
  void replan_for_obstacles(double t);

  Scene scene_;
  EngineConfig cfg_;
  std::unique_ptr<PlanExecutor> exec_;
  Estimator estimator_;
  io::VehicleLink link_;

  Mode mode_ = Mode::kIdle;
  bool ready_ = false;
  bool link_connected_ = true;
  double start_t_ = -1;
  PoseAcquisition acquisition_;
  std::optional<Pose2> start_pose_;
  std::string pending_out_;                ///< bytes a command produced between ticks
  std::optional<ActiveReference> ref_;     ///< what the vehicle follows now
  std::optional<ActiveReference> paused_;  ///< the trajectory a pause interrupted
  After after_stop_ = After::kNothing;
  std::optional<MissionInfo> mission_;
  std::deque<MissionInfo> history_;
  std::uint64_t next_id_ = 1;
  std::uint64_t ticket_counter_ = 0;
  std::uint64_t plan_ticket_ = 0;  ///< the plan job whose result is awaited (0: none)
  double plan_handover_ = -1;      ///< when its trajectory takes over (-1: when ready)
  double plan_requested_t_ = 0;
  int late_plans_ = 0;
  std::optional<PlanOutcome> outcome_;  ///< arrived, waiting for its handover time
  std::vector<Vec2> path_;
  std::vector<Vec2> trajectory_samples_;  ///< the reference's geometry for the state (cached)
  std::unique_ptr<TrackingController> controller_;
  std::vector<ServiceError> errors_;
  std::deque<ServiceEvent> events_;
  std::uint64_t event_seq_ = 0;
  long dropouts_ = 0;
  double last_accepted_t_ = 0;       ///< capture time of the newest accepted tracker pose
  double last_odometry_t_ = -1;      ///< receive time of the newest odometry fed to the estimator
  double next_telemetry_t_ = 0;      ///< when the next status report ('?') is asked for
  double link_grace_until_ = 0;      ///< after an unlock: the fresh ok is still on its way
  double next_version_query_t_ = 0;  ///< start-up: $I is asked again every second
  std::string startup_link_note_;    ///< why the link was not answering during start-up
  ServiceState state_;
  TickRecord record_;
  mutable std::mutex world_mutex_;  ///< guards the pointer world_ only (written by the loop)
  std::shared_ptr<const PlanWorld> world_;
  // ---- obstacle safety (engine_safety.cpp): the sonars' layer, the fields,
  // protective stops, slow-downs, replanning around detected obstacles.
  void safety_setup();
  void safety_feed(double t);
  /// The heading swing's shape after the sensors that see (safety::choose_sweep).
  void follow_the_sensors(double t);
  /// The heading's attention on a standing object beside the way ahead
  /// (safety::attention_offset): on once one is there and the last blend settled,
  /// off once none has been for attention_hold.
  void attend(double t);
  void safety_decide(double t);
  /// An obstacle plan failed: stay (or come to) rest, blocked, and retry.
  void obstacle_plan_failed(double t, const std::string& why);
  void obstacle_plan_applied();
  /// A protective stop from motion; `new_object`: for a newly seen object
  /// (EngineConfig::new_object_replan_delay).
  void safety_hold(double t, const std::string& why, bool new_object = false);
  void safety_at_rest(double t);
  /// Where `traj` (starting at service time t0) would drive, with the heading
  /// swing, in a direction whose responsible sonar does not see; empty when it
  /// never does (or without sonars).
  [[nodiscard]] std::string needs_a_blind_sonar(const Trajectory& traj, double t0,
                                                const safety::HeadingTurn& turn,
                                                double from_tau = 0, double horizon = 1e300) const;
  /// A plan from rest (starting at t) whose way needs a sonar that does not see with the
  /// heading as it is turned now: the first turn of the whole heading (pi, then +-pi/2)
  /// after which it would not, turned at rest before the plan starts (`start` moves to
  /// the earliest time from which the plan's way needs no such sonar). None: the plan as it is
  /// (docs/safety.md "A dead sensor where the vehicle goes").
  void turn_towards_a_seeing_sonar(const Trajectory& traj, double t, double& start);
  /// Driving the last part of the way to the goal with the heading turned: the turn
  /// back starts as early as it can without the way needing a sonar that does not see
  /// (the rest of it at rest at the goal, before docking).
  void turn_back_before_the_goal(double t);
  /// The turn from the heading's turn at t back to none, the short way.
  [[nodiscard]] safety::HeadingTurn turn_back(double t) const;
  /// The turn from the heading's turn at t to `to` (rad off the planned heading), the
  /// short way, time-optimal within the rotation limits and the wheels (turn_limits).
  [[nodiscard]] safety::HeadingTurn turn_from_now(double to, double t) const;
  /// The heading's turn (turn_) at t.
  [[nodiscard]] double turned(double t) const;
  /// The estimate with the heading's turn taken out: where plans from rest start.
  [[nodiscard]] Pose2 planned_pose(double t) const;
  /// Where `traj` (from rest at service time t0, heading swing included) would
  /// be stopped by the protective field against the layer's points within its
  /// first field_check_horizon: the planner's view (circles, shrunk near the
  /// vehicle; cut corners) and the field's disagree there. Empty when never.
  [[nodiscard]] std::string stopped_by_the_field(const Trajectory& traj, double t0,
                                                 const safety::HeadingTurn& turn) const;
  /// At rest after the field refused a plan from here (stopped_by_the_field), or
  /// against something that has touched the vehicle for touch_wait:
  /// a short straight move away from the detected points near it, as far as a
  /// plan needs to leave them with the field's margin, into a direction whose
  /// sonar sees it free (and free of the scene's obstacles); never near a
  /// moving track. True when started (the hold goes on; the plan from rest
  /// follows at its end).
  bool back_off(double t, const Pose2& here, const std::vector<safety::Track>& moving);
  /// The reference with the heading swing of the sonars (docs/safety.md).
  [[nodiscard]] TrajectoryState swung(const TrajectoryState& ref, double t) const {
    return swung(ref, t, turn_);
  }
  [[nodiscard]] TrajectoryState swung(const TrajectoryState& ref, double t,
                                      const safety::HeadingTurn& turn) const;
  void replan_around_obstacles(double t, bool moving);
  void swap_world(std::vector<Obstacle> detected);
  void publish_safety(double t);
  void record_safety();
  /// The layer's points and, still fresh at time t, those a back-off moved
  /// away from (out of view now): what the plans from rest keep clear of.
  [[nodiscard]] std::vector<safety::ObstaclePoint> standing_points(double t) const;
  [[nodiscard]] std::vector<Obstacle> current_detected(Vec2 vehicle) const;
  /// mm the planner keeps around a detected point now (DetectedObstacleConfig).
  [[nodiscard]] double detected_point_radius() const;
  /// A sensor has failed (SonarView::failed: not one still to report after start-up).
  [[nodiscard]] bool a_sensor_has_failed() const;
  /// The movers out of view lately (near surface and far side), for the at-rest hold.
  [[nodiscard]] std::vector<safety::Track> out_of_view_bodies() const;
  /// Before resuming along `way` (world) from `here` at rest: when it starts in a blind sector
  /// near something detected, turns the heading so that a live cone looks along it and returns
  /// true (judged again once the turn settled: EngineConfig::look_before_resuming).
  bool look_along(double t, const Pose2& here, Vec2 way);
  /// The heading back to where it was before a look (look_along): with every plan requested
  /// (the way is decided) and an operator's resume.
  void look_back(double t);
  std::optional<safety::ObstacleLayer> layer_;
  safety::PoseHistory pose_history_;
  bool sonar_reports_ = false;  ///< the firmware reports sonars (0.3.0)
  bool field_refused_ = false;  ///< the last plan from rest was one the field would stop
  double touch_since_ = -1;     ///< at rest, since when something touches the vehicle (or -1)
  /// The points a back-off moved away from: they stay obstacles for the plan
  /// from rest that follows, though the cones may no longer see them (a box
  /// beside the vehicle in a blind sector expires from the layer meanwhile).
  std::vector<safety::ObstaclePoint> backed_off_from_;
  bool protection_warned_ = false;        ///< the operator was told protection is off
  safety::SweepSchedule sweep_schedule_;  ///< the heading swing's shape and its last change
  unsigned sweep_seeing_ = ~0u;  ///< which sensors saw when the shape was last chosen (bit i)
  safety::Attention attention_;
  int attention_side_ = 0;            ///< the watched object's side of the travel (+1 left)
  double attention_seen_t_ = -1e300;  ///< when the attention's object was last there
  /// The whole heading turned while a sensor that does not see would look where the
  /// vehicle goes (turn_towards_a_seeing_sonar); back to none at rest at the goal, and
  /// none while no mission drives (the next plan starts from the heading as it is).
  safety::HeadingTurn turn_;
  double last_sonar_report_t_ = -1;
  safety::SafetyAssessment assessment_;
  SafetyMode safety_mode_ = SafetyMode::kClear;
  std::string safety_reason_;
  bool obstacle_hold_ = false;  ///< stopped (or braking) for an obstacle
  bool obstacle_plan_ = false;  ///< the awaited plan goes around detected obstacles
  /// The pending obstacle plan is an early detour while the way ahead is still
  /// free: failing it changes nothing (the fields stop the vehicle in time).
  bool detour_optional_ = false;
  double hold_since_ = 0, next_obstacle_try_t_ = 0, next_slow_t_ = 0;
  bool hold_for_a_new_object_ = false;  ///< the hold began with a new-object stop
  std::optional<double> look_from_;     ///< the turn before the look (rad), while it lasts
  bool looked_this_hold_ = false;       ///< a look was made since the latest stop
  double new_object_stop_t_ = 0;        ///< s: when the latest stop for a newly seen object came
  double stuck_since_ = -1;             ///< first protective stop without progress since (-1: none)
  double stuck_togo_ = 0;               ///< mm from the next target (via point, goal) then
  std::size_t stuck_via_ = 0;           ///< via points passed then
  double last_held_t_ = -1e300;         ///< s: the last tick of an obstacle hold
  double requested_cap_ = 0;            ///< the awaited plan's speed cap
  double speed_cap_ = 0;                ///< the current trajectory's speed cap (0: none)
  SafetyInfo safety_info_;
  double last_safety_t_ = -1;
  double last_tick_t_ = -1;
  double mission_running_s_ = 0;        ///< s the mission mission_clock_id_ ran, not paused
  std::uint64_t mission_clock_id_ = 0;  ///< the mission mission_running_s_ counts for
  /// Closest approach of the reference to the next via point not yet passed (mm).
  double via_closest_ = 1e300;
  void track_via(const Vec2& reference);
};

}  // namespace mecanum::service
