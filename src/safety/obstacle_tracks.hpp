#pragma once
// Detected obstacles over time: each new unexplained echo (the point on its
// sensor's axis at the measured range, world frame) is associated with the
// nearest track whose prediction lies within a gate, else it starts a new one.
// Each track's position and velocity follow a bounded alpha-beta filter, so
// the fields can size themselves with how fast an obstacle closes in
// (safety_field.hpp), not only with the vehicle's own speed.
//
// The echo lies on the sensor's axis, so a track measures mostly the range
// rate along that axis: the component that matters for an approach. The
// vehicle's own motion is already taken out (echoes are placed with the pose
// at capture time, obstacle_layer.hpp). Pure: time is an argument.

#include <cstddef>
#include <vector>

#include "core/pose2.hpp"

namespace mecanum::safety {

struct TrackConfig {
  /// mm: an echo this near a track's prediction belongs to it. Two sensors'
  /// axes meet one object up to ~an arc apart (30 deg at 600 mm: 310 mm).
  double gate = 350.0;
  /// mm/s: no obstacle of the judged kinds is faster (a running person is
  /// ~3 m/s, a walking one 1.4 m/s); bounds what noise can make of a track.
  double max_speed = 2000.0;
  /// Filter gains: position 0.5 follows within two readings; velocity 0.25
  /// converges within ~6 readings (one sensor: ~1 s) and halves the noise of
  /// the raw range rate (cm quantisation over 0.16 s: +-60 mm/s).
  double alpha = 0.5, beta = 0.25;
  /// s: the velocity update uses at least this interval (two sensors may
  /// report the same object a few ms apart: no 1/dt blow-up).
  double min_dt = 0.12;
  /// s without an echo before the track is gone: an obstacle passing over or
  /// close beside the vehicle is not seen by any cone for a few seconds, and
  /// its extrapolation is the best guess of where it is meanwhile.
  double lifetime = 2.5;
  std::size_t max_tracks = 16;
  /// s a track is remembered after it was last seen moving, when it no longer
  /// is (lost: no echo for `lifetime`; or its speed fell below the threshold):
  /// an obstacle that comes so close or so far beside the vehicle that no cone
  /// sees it any more (within a sensor's minimum range, in a blind sector) is
  /// still there, and its echo may have stopped closing in only because the
  /// cone now sees its edge (a trolley passing beside: the range stays while
  /// the body comes on). Its extrapolation from its last moving state says
  /// when it has passed (engine: nothing starts from rest while it may still
  /// be within the hold distance, docs/safety.md "Obstacles out of view").
  double lost_memory = 8.0;
  /// mm a track must have travelled while moving to be remembered so. 400 kept
  /// more of a standing box's false movers (the swinging cone's range jump onto a
  /// nearer face, 100-300 mm) from holding the vehicle at rest; but a trolley seen
  /// moving only briefly before it left every cone (one that starts from rest
  /// beside the vehicle, side-diagonal) was forgotten, and the vehicle drove or
  /// resumed into it. The safer side (docs/safety.md "Obstacles out of view":
  /// lockstep 29 scenes x 64 seeds, in contact 28 -> 21; standing cases remembered
  /// as a mover 116 -> 213 of 400, which cost the box scenes no measurable time).
  double lost_min_travel = 100.0;
  /// s a track is remembered that was still moving at its last echo but travelled less than
  /// lost_min_travel: a body seen moving only briefly before it left every cone. A head-on
  /// trolley seen over 0.37 s (92 mm) by the front cone of a vehicle stopped beside its way
  /// was forgotten 2.5 s later, still beside the vehicle: it resumed into it (head-on seed 39).
  /// Shorter than lost_memory: a few echoes give a rough velocity, along the axis only (it
  /// points at the vehicle rather than past it), so the extrapolation holds a vehicle at rest
  /// until the bound; 8 s cost the lockstep sweep's crossings 1.5-3.7 s a run, 5 s 1.2-2.8 s,
  /// with the same contacts (docs/safety.md "Obstacles out of view").
  double brief_lost_memory = 5.0;
  /// mm/s: slower tracks count as standing: the filter's residual noise, and the
  /// apparent range rate of a standing wall seen obliquely while the cone sweeps along it.
  double min_moving_speed = 120.0;
  /// mm/s: the threshold for a vehicle at rest deciding whether it may start
  /// (moving_before_a_vehicle_at_rest): its own range rates are noise only (the
  /// filter's residual, ~+-30 mm/s), and a person walking obliquely past its side reads
  /// much less than their speed (0.4 m/s read 110 mm/s: the vehicle started into them).
  double at_rest_moving_speed = 80.0;
  /// Share of the slide a sensor's tracks count while it watches a standing object
  /// with the heading held (ObstacleLayer::watch; heading_sweep.hpp, attention): only
  /// the translation moves its cone then, and a person it watches walking at 0.3 m/s
  /// towards the way read below 120 + the full 200 mm/s slide until inside the field
  /// (`mecanum sim`, a person standing 1.1 m beside the way: 9 of 16 runs hit with
  /// the full slide, 1 of 16 with half).
  double watched_slide_share = 0.5;
  /// A track that came on towards its sensor over reversed_min_travel (along its fastest
  /// velocity) and now reads slower in the other direction: that reading is no moving state
  /// of its own, and once no echo has come for reversed_unseen the track is remembered in
  /// its last state coming on (out_of_view_movers). Mostly a body passing beside the vehicle:
  /// leaving the cone, its nearest echo recedes along its flank, then none comes (head-on trolleys
  /// at 250 mm/s came on 680-730 mm, read 200 mm/s away from the vehicle at rest they were about to
  /// pass, and it resumed into them 0.65-0.9 s later). A person crossing a cone reads the same but
  /// comes on only while their disc enters it (~280 mm): their reversal is walking on (held for as
  /// coming on, a crossing cost its vehicle 3-5 s more). Off: such a track counts as moving away
  /// (the rule before; tests compare with it).
  bool hold_reversed = true;
  double reversed_min_travel = 400.0;  ///< mm
  /// s from its newest echo's capture to the latest update (ObstacleTracker::update): the
  /// next echo of a body still in the cone is taken 0.16 s later (one sonar cycle) and
  /// reaches the host up to ~0.2 s after that (the report's age, the 0.1 s poll).
  double reversed_unseen = 0.5;
  int min_updates = 3;  ///< echoes before a track's velocity is trusted
  /// A range jump between two echoes of one track that the cone's own move
  /// can explain (docs/safety.md "A different part of a standing object") is
  /// no motion until the next echo confirms it. Off: every range change is
  /// the object's (the rules before; tests compare with it).
  bool view_change = true;
  /// rad beyond the cone's half angle that still counts as looked at: the
  /// heading estimate's error (~5 mrad) and the beam's soft edge.
  double view_edge = 0.02;
};

/// One echo as the sensor took it: its world pose then, the measured range
/// and the cone's full opening angle (0: a ray, no view of its own).
struct Echo {
  Pose2 sensor;
  double range = 0;
  double fov = 0;
  /// Something was seen at this echo's arc well before this track's newest
  /// echo (obstacle_layer.hpp): a standing object's part may have come into
  /// view. Without it a jump is no view change (a walker arriving somewhere
  /// nothing stood before).
  bool seen_before = true;
  /// A point seen standing well before this echo lies inside its cone at its
  /// range (obstacle_layer.hpp): the reading is fully explained by what
  /// stood there, whatever the range did since this track's previous echo
  /// (the cone's edge sliding along an oblique face of a standing object).
  bool on_standing = false;
  [[nodiscard]] Vec2 point() const;  ///< on the axis at the range (world)
};

/// Could the range change from echo `before` to echo `after` (same sensor)
/// come from a standing object seen in another part by the moved cone? Each
/// echo is the nearest surface inside its cone, and says the cone is free
/// nearer than it. A nearer echo is a standing object's only if part of the
/// new arc (the new cone at the new range) lies where the earlier reading did
/// not see free (outside its cone, or beyond its range); a farther one only
/// if part of the earlier arc lies where the new reading does not see free.
/// Otherwise something moved. Ranges within `tolerance` are no change.
bool view_change_explains(const Echo& before, const Echo& after, double tolerance, double edge);

struct Track {
  Vec2 p;           ///< world frame, mm, at time t
  Vec2 v;           ///< world frame, mm/s
  double t = 0;     ///< s, the newest echo
  int updates = 0;  ///< echoes associated so far
  int sensor = -1;  ///< the one sensor whose echoes feed it
  /// mm/s: how fast the sensor swept sideways across its axis lately (decaying
  /// maximum): an echo sliding along a standing object while the cone sweeps
  /// shows up to about this much apparent range rate, so only a track faster
  /// than min_moving_speed + sweep counts as moving.
  double sweep = 0;
  double since = 0;  ///< s, the first echo
  /// Its last moving state (update): position and time when it was last
  /// moving, and its fastest velocity while moving; where it first moved;
  /// moved: ever moving.
  bool moved = false;
  Vec2 moving_p{}, moving_v{}, moving_from{};
  double moving_t = 0;
  Echo last{};  ///< the newest echo (its sensor pose, range, cone)
  /// mm along the axis by which the newest echo was nearer (< 0) or farther
  /// than the track's prediction: two surprises nearer in a row are a manoeuvre.
  double last_surprise = 0;
  /// The velocity came from a range jump the cone's own move explains
  /// (view_change): not trusted until the next echo confirms it.
  bool doubt = false;
  bool restart = false;  ///< the next echo starts the velocity afresh (two-point)
  /// Echoes counted towards min_updates since the track last started afresh
  /// on a standing point (Echo::on_standing; that one counts as
  /// min_updates - 1: the next echo decides), else all of them.
  int since_standing = 0;
  /// Echoes in a row whose range (from each new sensor pose to the previous
  /// echo's point) stayed within the noise: the object was watched standing.
  int steady = 0;
  [[nodiscard]] Vec2 at(double time) const { return p + v * (time - t); }
};

/// The first of `tracks` within `distance` of `c` at time t, or moving towards
/// `c` and coming within `distance` of it during the next `horizon` seconds
/// (nullptr if none).
const Track* approaching(const std::vector<Track>& tracks, Vec2 c, double t, double distance,
                         double horizon);

class ObstacleTracker {
 public:
  explicit ObstacleTracker(TrackConfig cfg = {}) : cfg_(cfg) {}
  /// A new unexplained echo at world point p taken at time t by `sensor`,
  /// whose axis points along the unit vector `axis` (world frame). A track
  /// follows one sensor and keeps only the velocity along its axis: the range
  /// rate, what the sensor measures; the apparent sideways motion of an echo
  /// while the cone sweeps along a standing object is no motion.
  /// `sensor_velocity` (world, mm/s) is the sensor's own motion then.
  void observe(Vec2 p, double t, int sensor, Vec2 axis, Vec2 sensor_velocity = {});
  /// The same for an echo with its sensor's pose and cone: a range jump the
  /// cone's move explains (view_change_explains, where something stood
  /// before: Echo::seen_before) puts a track not yet moving in doubt until
  /// its next echo confirms the motion; unconfirmed, the velocity restarts
  /// from the jumped echo. An echo nearer than predicted by more than the
  /// noise twice in a row (a manoeuvre) takes the two-point rate when faster.
  /// A jump the cone's move explains onto a standing point (Echo::on_standing)
  /// starts the track afresh there, moving or not: its range change is no
  /// motion (docs/safety.md "Where something already stood").
  /// Returns the echo's track when it counts as moving after it (moving()), else
  /// nullptr; valid until the tracker changes.
  const Track* observe_echo(const Echo& e, double t, int sensor, Vec2 sensor_velocity = {});
  /// Forgets tracks older than the lifetime at time t.
  void update(double t);
  [[nodiscard]] const std::vector<Track>& tracks() const { return tracks_; }
  /// The tracks whose velocity is trusted and above min_moving_speed.
  [[nodiscard]] std::vector<Track> moving() const;
  /// The same with at_rest_moving_speed as the threshold: for a vehicle at rest, whose
  /// cones do not slide along anything (the sweep has decayed), so that a slower range
  /// rate is motion and not the view.
  [[nodiscard]] std::vector<Track> moving_before_a_vehicle_at_rest() const;
  /// The tracks whose velocity is not trusted yet (fewer than min_updates echoes).
  [[nodiscard]] std::vector<Track> unconfirmed() const;
  /// The tracks that were moving (over lost_min_travel) and are not any more
  /// (lost, or slowed below the threshold), or whose velocity now points against
  /// their fastest one with no echo since (TrackConfig::hold_reversed), within
  /// lost_memory of their last moving state: that state (position and time then, the
  /// fastest velocity), to extrapolate.
  [[nodiscard]] std::vector<Track> out_of_view_movers() const;
  [[nodiscard]] const TrackConfig& config() const { return cfg_; }

 private:
  TrackConfig cfg_;
  [[nodiscard]] bool is_moving(const Track& k, double min_speed) const;
  [[nodiscard]] bool is_moving(const Track& k) const { return is_moving(k, cfg_.min_moving_speed); }
  /// Moving at some time, over at least lost_min_travel.
  [[nodiscard]] bool travelled(const Track& k) const;
  /// Its reading points against its fastest one, after coming on over reversed_min_travel
  /// (TrackConfig::hold_reversed).
  [[nodiscard]] bool reversed(const Track& k) const;
  std::vector<Track> tracks_;
  std::vector<Track> lost_;
  double now_ = -1e300;  ///< s, the latest update's time (what "no echo since" counts to)
};

}  // namespace mecanum::safety
