#pragma once
// The obstacle layer: what the sonars say about the world around the vehicle,
// as world-frame points (like Nav2's range sensor layer).
//
// Each new reading with an echo becomes an arc of points across its cone at
// the measured range, placed with the *estimated* pose at the time the reading
// was taken (the report's arrival minus the reading's age), so a reading that
// is 150 ms old lands where the obstacle was, not 150 ms of travel further on.
// Echoes explained by the static scene (the arc passes within the tolerance of
// a known obstacle) mark nothing: the planner already keeps clear of them.
// Every reading clears the points inside its cone nearer than its range (no
// echo: up to range_max), and points expire after point_lifetime.
//
// A sensor without a reading for more than stale_cycles of its cycle, or one
// the firmware reports dead, is not seeing: its direction counts as blocked
// (safety_field.hpp). Pure: time and the pose are arguments.

#include <cstddef>
#include <functional>
#include <vector>

#include "core/pose2.hpp"
#include "safety/obstacle_tracks.hpp"
#include "safety/sonar.hpp"

namespace mecanum::safety {

struct ObstacleLayerConfig {
  /// Points per arc: 7 across 30 deg is 5 deg apart, 87 mm at 1 m (less than a
  /// person's width, so no gap in the arc lets a plan through).
  int arc_points = 7;
  /// s a point lives without being seen again: long enough to bridge a few
  /// missed echoes (about 2 %) and to remember an obstacle that left the cone
  /// beside the vehicle; short enough that a person gone blocks nothing for long.
  double point_lifetime = 2.0;
  /// mm: an echo within this (plus the sensor noise, 1 % + 5 mm) of a static
  /// obstacle is explained by it: the firmware's whole centimetres (10 mm),
  /// the tracker's pose error (~13 mm), the heading error's lever at range
  /// (0.01 rad at 2 m: 20 mm), the vehicle's travel within one report's age
  /// uncertainty (~10 mm); measured: a wall's echo at 1.2 m landed 48 mm off
  /// with 30 mm (demo-hall, seed 7).
  double static_tolerance = 60.0;
  /// s between two readings of one sensor: four sensors round robin, >= 35 ms
  /// apart against cross-talk, so 4 x 35 = 140 ms, plus the bus: 160 ms.
  double sonar_cycle = 0.16;
  int stale_cycles = 3;           ///< older than this many cycles: stale (fail safe)
  std::size_t max_points = 1024;  ///< bounded memory: the oldest go first
  /// s a point that expired unseen (not seen free: out of every cone, e.g.
  /// a box beside the vehicle in a blind sector) still makes an echo there a
  /// known object, not a newly seen walker (new_objects); 0: none.
  double known_memory = 10.0;
  /// s and mm: an echo whose arc passes this near a point seen at least this
  /// long before the echo may be another part of a standing object coming
  /// into a moved cone (Echo::seen_before, docs/safety.md "A different part of
  /// a standing object"); a walker's own older echoes lie behind it.
  double seen_before_age = 0.5;
  double seen_before_distance = 150.0;
  /// mm: points this near one another are one place (ObstacleLayer::unseen keeps
  /// one point per place).
  double stood_distance = 80.0;
  /// An echo is on a standing point (Echo::on_standing) when a point seen at
  /// least seen_before_age before it lies inside its cone (widened by the
  /// tracks' view_edge) within this many noise widths (1 % + 5 mm of the
  /// range, sigma) plus standing_slack of its range: three sigma of the
  /// range noise, the whole centimetres and the pose error. A walker's own
  /// older echoes lie >= 150 mm behind it (0.5 s at >= 0.3 m/s).
  /// Off: no echo is on a standing point (the rules before; tests compare).
  bool standing_echoes = true;
  double standing_sigmas = 3.0;
  double standing_slack = 10.0;
  TrackConfig tracks;  ///< the unexplained echoes over time (obstacle_tracks.hpp)
};

struct ObstaclePoint {
  Vec2 p;    ///< world frame, mm
  double t;  ///< s, when the reading was taken
  /// Its echo fed a track moving then (ObstacleTracker::moving): it was where a
  /// mover passed, not something standing; never remembered unseen.
  bool mover = false;
};

/// Distance (mm) from a world point to the nearest static obstacle (<= 0: inside one).
using StaticDistance = std::function<double(Vec2)>;
/// The estimated vehicle pose at a time (s).
using PoseAt = std::function<Pose2(double)>;

class ObstacleLayer {
 public:
  ObstacleLayer(std::vector<SonarMount> mounts, ObstacleLayerConfig cfg,
                StaticDistance static_distance);

  /// A status report: readings[i] belongs to mounts()[i]; t_report is when the
  /// firmware sent it (host time). Readings already seen (same capture time)
  /// are skipped; a size mismatch is ignored (validated by the caller).
  void add_report(double t_report, const std::vector<SonarReading>& readings,
                  const PoseAt& pose_at);
  /// Sensor `index` (-1: none) watches a standing object with the heading held
  /// (heading_sweep.hpp, attention): its tracks count TrackConfig::watched_slide_share
  /// of the vehicle's slide across its axis.
  void watch(int index) { watched_ = index; }
  /// Expires points and classifies the sensors at time t; views at `pose`.
  void update(double t, const Pose2& pose);

  [[nodiscard]] const std::vector<SonarMount>& mounts() const { return mounts_; }
  [[nodiscard]] const std::vector<ObstaclePoint>& points() const { return points_; }
  /// The points of standing objects that aged out unseen (no cone saw their place
  /// free since), within known_memory: still there as far as the sonars know (a box's
  /// corner in a blind sector beside the vehicle), unless a moving track's echoes
  /// made them (ObstaclePoint::mover: a walker's trail). Seen once is enough: a box
  /// seen twice before it fell into a blind sector is still there. One per place: a
  /// point goes there only when no newer point within stood_distance still lives.
  [[nodiscard]] const std::vector<ObstaclePoint>& unseen() const { return unseen_standing_; }
  [[nodiscard]] const std::vector<SonarView>& views() const { return views_; }
  /// The unexplained echoes tracked over time (their velocity).
  [[nodiscard]] const ObstacleTracker& tracker() const { return tracker_; }
  /// Newly seen objects: the tracks whose velocity is not trusted yet and
  /// that lie near no echo older than their own first one by `known_age`
  /// (a box seen for a while by another sensor is no new object).
  [[nodiscard]] std::vector<Track> new_objects(double known_age, double near) const;
  [[nodiscard]] const ObstacleLayerConfig& config() const { return cfg_; }
  /// Echoes the static scene explained (for tests and the log).
  [[nodiscard]] std::size_t explained() const { return explained_; }

 private:
  struct Sensor {
    double taken_t = -1e300;  ///< capture time of the newest reading processed
    double good_t = -1e300;   ///< capture time of the newest echo / no-echo reading
    SonarReading last;
    bool ever = false;
  };
  void clear_cone(const Pose2& sensor, double fov, double range);
  std::vector<SonarMount> mounts_;
  ObstacleLayerConfig cfg_;
  StaticDistance static_distance_;
  std::vector<Sensor> sensors_;
  int watched_ = -1;
  double first_report_t_ = -1;  ///< arrival time of the first status report with sonars
  std::vector<ObstaclePoint> points_;
  std::vector<ObstaclePoint> expired_;          ///< aged out unseen, within known_memory
  std::vector<ObstaclePoint> unseen_standing_;  ///< those of them that stood (unseen())
  std::vector<SonarView> views_;
  ObstacleTracker tracker_;
  std::size_t explained_ = 0;
};

}  // namespace mecanum::safety
