#pragma once
// Protective and warning fields: speed-dependent rectangles in the direction
// of travel, and what they say about the obstacle layer (docs/safety.md).
//
//   protective length  L_p(v) = v * latency + v^2 / (2 a_brake) + margin
//   warning length     L_w(v) = max(L_p(v) + v * warning_time, v * approach_time)
//
// both measured from the vehicle's outline (a disc of vehicle_radius), width
// 2 (vehicle_radius + lateral_margin); a point's distance is how far that
// disc (radius + lateral margin) travels before it meets the point. Something inside the protective
// field means the vehicle, braking now, could not stop short of it: a controlled stop. Inside the
// warning field: slow down to the speed whose warning field ends before it: warning_time of travel
// before the protective field would fire, and the time to collision at the commanded velocity >=
// approach_time (the approach limit). A sensor that is dead or stale blocks the directions it is
// responsible for (the sector nearer its axis than any other's): the free distance there is 0 (fail
// safe). A direction outside every live cone (a blind sector between two cones) is limited to the
// speed that can stop within the sensed distance: how far along it an obstacle of
// min_obstacle_radius would still reach into a live cone (just beside a cone: all the way; at 45
// deg between two: nowhere, and then blind_sensed_distance).

#include <limits>
#include <string>
#include <vector>

#include "core/pose2.hpp"
#include "safety/obstacle_layer.hpp"
#include "safety/obstacle_tracks.hpp"
#include "safety/sonar.hpp"

namespace mecanum::safety {

struct SafetyFieldConfig {
  /// s from an echo to the wheels braking, worst case (docs/safety.md):
  /// the reading waits up to one sonar cycle (0.16 s) in the firmware until
  /// the host asks ('?', every 0.1 s), the radio takes up to 30 ms each way,
  /// the host's tick 10 ms, the motors' lag 50 ms: 0.16 + 0.1 + 0.03 + 0.01
  /// + 0.03 + 0.05 = 0.38 s.
  double latency = 0.38;
  /// mm beyond the stopping distance: the tracking error (~13 mm), the sonar's
  /// noise at 1 m (15 mm), the planner's safety margin (<= 60 mm) and the
  /// obstacle points' radius (detected_obstacles.hpp), rounded up.
  double margin = 120.0;
  /// mm/s^2: how hard a protective stop brakes, when harder than the scene's
  /// limits.a (a mission's comfort limit, 150 in the shipped scenes). Still a
  /// ramp along the path, below the firmware's own ramp (settings `accel`,
  /// 800 mm/s^2) so the firmware never clips it, and far below what the
  /// wheels' grip allows (docs/safety.md "Protective deceleration").
  double protective_decel = 500.0;
  double approach_time = 1.0;  ///< s: time to collision at the commanded velocity, at least
  /// s of travel between the warning and the protective field: time for a
  /// slow-down (a replan with a speed cap, 50 ms handover) to take effect.
  double warning_time = 0.5;
  double lateral_margin = 60.0;  ///< mm each side of the vehicle's outline
  /// mm, the floor of the sensed distance: in a blind sector the nearest cone's edge meets the
  /// vehicle's swept corridor about this far beyond its outline (the kit's front cone from (200, 0)
  /// at +-15 deg meets the 45 deg corridor's edge 416 mm from the centre, 141 mm beyond a 275 mm
  /// outline).
  double blind_sensed_distance = 140.0;
  /// mm: the smallest obstacle the blind-sector rule counts on (a leg, a
  /// table leg: 100 mm); part of it inside a cone is an echo.
  double min_obstacle_radius = 100.0;
  double min_speed = 20.0;  ///< mm/s: slower counts as at rest (no field)
  /// Limit travel into blind sectors (above). Off by default: docs/safety.md
  /// "Blind sectors" says why (every diagonal leg replanned slower, missions
  /// 20-30 % longer, while the fields still stop for what the cones see).
  bool limit_blind_sectors = false;
  /// mm beyond the fields' half width that a moving obstacle's predicted echo
  /// must keep from the braking vehicle's centre line: the echo is the
  /// obstacle's near surface (+-1 % + 5 mm), the track's prediction error over
  /// ~1.5 s (~50 mm at 30 mm/s velocity error) and the tracking error (~13).
  double track_margin = 100.0;
  double track_step = 0.05;  ///< s between the predicted instants checked
  /// mm/s: a newly seen object (no trusted velocity yet) may be a person
  /// walking at up to this speed towards the vehicle's way: the vehicle stops
  /// when such a walker could reach it before it is at rest (docs/safety.md
  /// "Newly seen objects"). The shipped scenes' walkers cross at 250-470 mm/s.
  double walker_speed = 500.0;
};

/// v * latency + v^2 / (2 a): how far the vehicle travels from an echo to rest.
double stopping_distance(double v, double latency, double a_brake);

struct FieldInput {
  Pose2 pose;     ///< estimate, world frame
  Vec2 velocity;  ///< commanded (reference) velocity, world frame, mm/s
  double vehicle_radius = 0;
  double a_brake = 0;  ///< mm/s^2: the scene's acceleration limit (what stop_at brakes at)
  double v_max = 0;    ///< mm/s: the scene's speed limit (the fields' speed when probing)
  double t = 0;        ///< s, now (the tracks' predictions are taken from here)
};

struct SafetyAssessment {
  enum class Verdict { kClear, kSlow, kStop };
  Verdict verdict = Verdict::kClear;
  double speed_limit = std::numeric_limits<double>::infinity();    ///< mm/s the way ahead allows
  double free_distance = std::numeric_limits<double>::infinity();  ///< mm beyond the outline
  std::string reason;  ///< what limits: an obstacle, a dead sonar, a blind sector
  bool blind = false;  ///< the speed limit is the blind sector's (no obstacle)
  /// The sonar responsible for the direction of travel does not see (dead or
  /// stale): that direction is blocked (fail safe), whatever else is known.
  bool sensor_failed = false;
  /// A newly seen object a walker could come from is among the reasons for the stop
  /// (there may be a point in the field too): it may be a person crossing, who is gone
  /// in a moment.
  bool new_object = false;
  std::vector<Vec2> protective, warning;  ///< world polygons (empty at rest)
};

/// The fields for the velocity in `in` against the layer's points and sensors,
/// and against the moving obstacles' tracks (closing speed): a track whose
/// predicted position meets the vehicle while it brakes from now (latency, then
/// a_brake) is a stop; one it would meet after warning_time more of travel
/// limits the speed to the largest that avoids that. Only obstacles that
/// approach the vehicle and meet it ahead of its centre count (stopping does
/// not help against one coming from behind). A newly seen object (its echo
/// ahead of the vehicle's centre) from which a walker at walker_speed could
/// come within the tracks' clearance of the vehicle's way to rest before the
/// vehicle is at rest is a stop too.
SafetyAssessment assess(const SafetyFieldConfig& cfg, const FieldInput& in,
                        const std::vector<ObstaclePoint>& points,
                        const std::vector<SonarView>& sonars,
                        const std::vector<Track>& moving_tracks = {},
                        const std::vector<Track>& new_objects = {});

/// Largest speed whose warning field (L_w) fits into `distance` mm (0 if none).
double speed_for_distance(const SafetyFieldConfig& cfg, double distance, double a_brake);

}  // namespace mecanum::safety
