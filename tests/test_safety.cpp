// The safety library alone: the obstacle layer, the fields and the detected
// obstacles, with hand-made readings whose geometry is known.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/angle.hpp"
#include "kinematics/mecanum.hpp"
#include "safety/detected_obstacles.hpp"
#include "safety/heading_sweep.hpp"
#include "safety/obstacle_layer.hpp"
#include "safety/safety_field.hpp"

using namespace mecanum;
using namespace mecanum::safety;

namespace {

constexpr double kPi = std::numbers::pi;

SonarReading echo(double range, double age = 0) {
  return {SonarReading::Kind::kRange, range, age};
}
SonarReading none(double age = 0) {
  return {SonarReading::Kind::kNoEcho, 0, age};
}
SonarReading dead() {
  return {SonarReading::Kind::kDead, 0, 0};
}

/// Four readings: the front one given, the others without echo.
std::vector<SonarReading> front(SonarReading r) {
  return {none(), r, none(), none()};
}

PoseAt still(Pose2 p) {
  return [p](double) { return p; };
}

/// The front and the right sensor of the kit alone.
std::vector<SonarMount> front_and_right() {
  return {{0x12, {200, 0, 0}, 0.5236, 40, 3000},
          {0x11, {0, -180, -std::numbers::pi / 2}, 0.5236, 40, 3000}};
}

}  // namespace

TEST(ObstacleLayer, AnEchoIsAnArcAcrossTheConeAtItsRange) {
  ObstacleLayer layer(default_sonars(), {}, {});
  layer.add_report(1.0, front(echo(1000)), still({}));
  layer.update(1.0, {});
  ASSERT_EQ(layer.points().size(), 7u);
  for (const auto& q : layer.points()) {
    // 1000 mm from the front sensor at (200, 0), within +-15 deg of its axis.
    EXPECT_NEAR((q.p - Vec2{200, 0}).norm(), 1000, 1e-6);
    EXPECT_LE(std::abs(std::atan2(q.p.y, q.p.x - 200)), 0.5236 / 2 + 1e-9);
  }
  EXPECT_EQ(layer.views()[1].status, SonarStatus::kEcho);
  EXPECT_EQ(layer.views()[0].status, SonarStatus::kClear);
}

TEST(ObstacleLayer, PointsArePlacedWithThePoseWhenTheReadingWasTaken) {
  // Driving +x at 200 mm/s; a reading 0.25 s old was taken 50 mm further back.
  const PoseAt moving = [](double t) { return Pose2{200.0 * t, 0, 0}; };
  ObstacleLayer layer(default_sonars(), {}, {});
  layer.add_report(2.0, front(echo(800, 0.25)), moving);
  layer.update(2.0, moving(2.0));
  ASSERT_FALSE(layer.points().empty());
  const Vec2 mid = layer.points()[3].p;  // the arc's middle: on the axis
  EXPECT_NEAR(mid.x, 200.0 * 1.75 + 200 + 800, 1e-6);
  EXPECT_NEAR(mid.y, 0, 1e-6);
}

TEST(ObstacleLayer, EchoesOfTheStaticSceneAreNotObstacles) {
  // A wall at x = 1200: the front sensor's echo at 1000 mm is explained by it.
  const StaticDistance wall = [](Vec2 p) { return std::abs(p.x - 1200); };
  ObstacleLayer layer(default_sonars(), {}, wall);
  layer.add_report(1.0, front(echo(1000)), still({}));
  EXPECT_TRUE(layer.points().empty());
  EXPECT_EQ(layer.explained(), 1u);
  // Something 400 mm nearer than the wall is not.
  layer.add_report(1.2, front(echo(600)), still({}));
  EXPECT_EQ(layer.points().size(), 7u);
}

TEST(ObstacleLayer, NoEchoClearsTheConeAndPointsExpire) {
  ObstacleLayer layer(default_sonars(), {}, {});
  layer.add_report(1.0, front(echo(1000)), still({}));
  layer.add_report(1.2, front(none()), still({}));
  EXPECT_TRUE(layer.points().empty());
  layer.add_report(1.4, front(echo(1000)), still({}));
  layer.update(1.4 + layer.config().point_lifetime - 0.01, {});
  EXPECT_EQ(layer.points().size(), 7u);
  layer.update(1.4 + layer.config().point_lifetime + 0.01, {});
  EXPECT_TRUE(layer.points().empty());
}

TEST(ObstacleLayer, NoEchoClearsTheWholeArcThoughTheHeadingEstimateMoved) {
  // The next reading's pose differs by the estimate's noise (here 0.01 rad): the arc's
  // edge point on the far side lies outside the nominal cone, and must go too.
  ObstacleLayer layer(default_sonars(), {}, {});
  layer.add_report(1.0, front(echo(1000)), still({}));
  ASSERT_EQ(layer.points().size(), 7u);
  layer.add_report(1.2, front(none()), still({0, 0, 0.01}));
  EXPECT_TRUE(layer.points().empty());
  // Beyond the view edge (0.02 rad) a point is not looked at, and stays.
  layer.add_report(1.4, front(echo(1000)), still({}));
  layer.add_report(1.6, front(none()), still({0, 0, 0.05}));
  EXPECT_FALSE(layer.points().empty());
}

TEST(ObstacleLayer, ANearerEchoClearsWhatLiesBetween) {
  ObstacleLayer layer(default_sonars(), {}, {});
  layer.add_report(1.0, front(echo(1500)), still({}));
  layer.add_report(1.2, front(echo(1600)), still({}));  // moved away: 1500 is cleared
  ASSERT_EQ(layer.points().size(), 7u);
  for (const auto& q : layer.points()) EXPECT_NEAR((q.p - Vec2{200, 0}).norm(), 1600, 1e-6);
}

TEST(ObstacleLayer, SilentOrDeadSensorsAreNotSeeing) {
  ObstacleLayer layer(default_sonars(), {}, {});
  layer.update(0.0, {});
  for (const auto& v : layer.views()) EXPECT_EQ(v.status, SonarStatus::kStale);  // never heard
  layer.add_report(1.0, {none(), none(), dead(), none()}, still({}));
  const double stale = layer.config().stale_cycles * layer.config().sonar_cycle;
  layer.update(1.0 + stale - 0.01, {});
  EXPECT_EQ(layer.views()[0].status, SonarStatus::kClear);
  EXPECT_EQ(layer.views()[2].status, SonarStatus::kDead);
  layer.update(1.0 + stale + 0.01, {});
  EXPECT_EQ(layer.views()[0].status, SonarStatus::kStale);
  // The same reading repeated (older each report) does not refresh it.
  layer.add_report(1.0 + stale + 0.05, {none(stale + 0.05), none(), none(), none()}, still({}));
  layer.update(1.0 + stale + 0.05, {});
  EXPECT_EQ(layer.views()[0].status, SonarStatus::kStale);
  EXPECT_EQ(layer.views()[1].status, SonarStatus::kClear);
}

// The firmware reports a sensor it has not pinged yet as dead: just after start-up
// that is no failure (the heading would turn for it, docs/safety.md), only once it
// answered before or still has not a few rounds later.
TEST(ObstacleLayer, ASensorNotPingedYetHasNotFailedButOneThatStoppedHas) {
  ObstacleLayer layer(default_sonars(), {}, {});
  const double stale = layer.config().stale_cycles * layer.config().sonar_cycle;
  layer.add_report(0.2, {none(), none(), none(), dead()}, still({}));
  layer.update(0.2, {});
  EXPECT_FALSE(layer.views()[3].sees());
  EXPECT_FALSE(layer.views()[3].reported) << "not pinged yet";
  EXPECT_TRUE(layer.views()[0].reported);
  // Still dead four stale times after the first report: dead from the start.
  layer.add_report(0.2 + 4 * stale + 0.1, {none(), none(), none(), dead()}, still({}));
  layer.update(0.2 + 4 * stale + 0.1, {});
  EXPECT_TRUE(layer.views()[3].reported);
  // One that answered and then stopped answering has failed at once.
  ObstacleLayer other(default_sonars(), {}, {});
  other.add_report(0.2, {none(), none(), none(), none()}, still({}));
  other.add_report(0.4, {none(), dead(), none(), none()}, still({}));
  other.update(0.4, {});
  EXPECT_EQ(other.views()[1].status, SonarStatus::kDead);
  EXPECT_TRUE(other.views()[1].reported);
}

namespace {

struct FieldRig {
  SafetyFieldConfig cfg;
  ObstacleLayer layer{default_sonars(), {}, {}};
  FieldInput in{{0, 0, 0}, {200, 0}, 275, 150, 200};
  FieldRig() {
    layer.add_report(1.0, {none(), none(), none(), none()}, still({}));
    layer.update(1.0, {});
  }
  SafetyAssessment with_point(Vec2 p) {
    std::vector<ObstaclePoint> pts{{p, 1.0}};
    return assess(cfg, in, pts, layer.views());
  }
};

}  // namespace

TEST(SafetyField, ProtectiveAndWarningFieldsFollowTheStoppingDistance) {
  FieldRig r;
  // v = 200 mm/s, a = 150 mm/s^2: 200 * 0.38 + 200^2 / 300 + 120 = 329.3 mm
  // protective, + 100 mm (0.5 s of travel) warning, beyond the 275 mm outline
  // and the 60 mm lateral margin.
  const double lp = 200 * 0.38 + 40000.0 / 300 + 120, lw = lp + 100;
  const SafetyAssessment in_field = r.with_point({335 + lp - 5, 0});
  EXPECT_EQ(in_field.verdict, SafetyAssessment::Verdict::kStop);
  EXPECT_FALSE(in_field.new_object);  // an obstacle in the field, not a new one nearby
  EXPECT_EQ(r.with_point({335 + lp + 5, 0}).verdict, SafetyAssessment::Verdict::kSlow);
  EXPECT_EQ(r.with_point({335 + lw + 5, 0}).verdict, SafetyAssessment::Verdict::kClear);
  // Beside the corridor (outline + lateral margin) or behind: nothing.
  EXPECT_EQ(r.with_point({400, 275 + 60 + 5}).verdict, SafetyAssessment::Verdict::kClear);
  EXPECT_EQ(r.with_point({-400, 0}).verdict, SafetyAssessment::Verdict::kClear);
  // Slowed to the speed limit, the warning field ends before the obstacle.
  const SafetyAssessment a = r.with_point({335 + lp + 50, 0});
  const double v = a.speed_limit;
  EXPECT_LT(v, 200);
  EXPECT_LE(v * 0.38 + v * v / 300 + 120 + v * 0.5, lp + 50 + 1e-6);
  EXPECT_LE(v * 1.0, lp + 50 + 1e-6);  // time to collision >= 1 s
  EXPECT_EQ(a.protective.size(), 4u);
}

TEST(SafetyField, ApproachLimitKeepsOneSecondToCollision) {
  FieldRig r;
  r.in.velocity = {50, 0};
  const SafetyAssessment a = r.with_point({335 + 400, 0});
  EXPECT_LE(a.speed_limit * 1.0, 400.0);
}

TEST(SafetyField, ADeadSonarBlocksItsDirectionOnly) {
  FieldRig r;
  r.layer.add_report(1.1, {none(), dead(), none(), none()}, still({}));
  r.layer.update(1.1, {});
  const auto ahead = assess(r.cfg, r.in, {}, r.layer.views());
  EXPECT_EQ(ahead.verdict, SafetyAssessment::Verdict::kStop);
  EXPECT_NE(ahead.reason.find("0x12 dead"), std::string::npos) << ahead.reason;
  r.in.velocity = {0, 200};  // left: its own sensor sees
  EXPECT_EQ(assess(r.cfg, r.in, {}, r.layer.views()).verdict, SafetyAssessment::Verdict::kClear);
  r.in.velocity = {0, 0};  // at rest: no field
  EXPECT_EQ(assess(r.cfg, r.in, {}, r.layer.views()).verdict, SafetyAssessment::Verdict::kClear);
}

TEST(SafetyField, BlindSectorsLimitTheSpeedToStopWithinTheSensedDistance) {
  FieldRig r;
  r.cfg.limit_blind_sectors = true;
  r.in.velocity = {141.4, 141.4};  // 45 deg: between the front and left cones
  const SafetyAssessment a = assess(r.cfg, r.in, {}, r.layer.views());
  EXPECT_EQ(a.verdict, SafetyAssessment::Verdict::kSlow);
  const double v = a.speed_limit;
  EXPECT_NEAR(v * 0.38 + v * v / 300, r.cfg.blind_sensed_distance, 1e-6);
  r.in.velocity = {200, 20};  // 5.7 deg: inside the front cone
  EXPECT_EQ(assess(r.cfg, r.in, {}, r.layer.views()).verdict, SafetyAssessment::Verdict::kClear);
  // 17 deg: just beside the front cone, which an obstacle on the way reaches into.
  r.in.velocity = {200 * std::cos(0.2967), 200 * std::sin(0.2967)};
  EXPECT_EQ(assess(r.cfg, r.in, {}, r.layer.views()).verdict, SafetyAssessment::Verdict::kClear);
}

TEST(DetectedObstacles, PointsBecomeCirclesThatLeaveTheVehicleFree) {
  std::vector<ObstaclePoint> pts;
  for (int k = 0; k < 7; ++k) pts.push_back({{1000, -90.0 + 30 * k}, 0});  // one arc
  pts.push_back({{400, 0}, 0});                                            // at the vehicle
  const auto obs = detected_obstacles(pts, {0, 0}, 375);
  double covered = 0;
  for (const auto& o : obs) {
    const auto& c = std::get<CircleObstacle>(o);
    EXPECT_GT((c.centre - Vec2{0, 0}).norm() - c.r, 375);  // the vehicle's start stays free
    if ((c.centre - Vec2{1000, 0}).norm() < 200) covered += 1;
  }
  EXPECT_GE(covered, 1);
  for (const auto& q : pts) {
    if (q.p.x < 500) continue;
    bool inside = false;
    for (const auto& o : obs) {
      const auto& c = std::get<CircleObstacle>(o);
      inside |=
          (q.p - c.centre).norm() <= c.r - (safety::DetectedObstacleConfig{}.point_radius - 0.1);
    }
    EXPECT_TRUE(inside) << q.p.x << "," << q.p.y;
  }
}

// Tracks: the velocity of a moving echo from noisy, quantised readings, bounded.
TEST(ObstacleTracks, AnEchoClosingInAt300MmPerSecondIsTrackedAsMovingAndAStandingOneIsNot) {
  ObstacleTracker tracker;
  const Vec2 axis{1, 0};
  std::uint32_t noise = 12345;
  for (int i = 0; i < 20; ++i) {
    const double t = 0.16 * i;
    noise = noise * 1664525u + 1013904223u;
    const double jitter = 10.0 * (static_cast<double>(noise >> 8) / (1u << 24) - 0.5) * 2.0;
    // cm quantised, like the firmware's ranges.
    const double closing = std::round((2000.0 - 300.0 * t + jitter) / 10.0) * 10.0;
    tracker.observe({closing, 0}, t, 1, axis);
    tracker.observe({std::round((1500.0 + jitter) / 10.0) * 10.0, 1500}, t, 2, axis);
  }
  const auto moving = tracker.moving();
  ASSERT_EQ(moving.size(), 1u);
  EXPECT_NEAR(moving[0].v.x, -300.0, 60.0);
  EXPECT_NEAR(moving[0].v.y, 0.0, 1e-9);  // along the sensor's axis only
  // Bounded: an echo jumping 1 m per reading is no faster than max_speed.
  ObstacleTracker jumpy;
  for (int i = 0; i < 10; ++i) jumpy.observe({(i % 2) * 300.0, 0}, 0.01 * i, 0, axis);
  for (const Track& k : jumpy.tracks()) EXPECT_LE(k.v.norm(), jumpy.config().max_speed + 1e-9);
  // Gone after the lifetime without echoes.
  tracker.update(0.16 * 19 + tracker.config().lifetime + 0.01);
  EXPECT_TRUE(tracker.tracks().empty());
}

TEST(ObstacleTracks, AnApproachingObstacleStopsTheVehicleEarlierThanAStandingOne) {
  SafetyFieldConfig cfg;
  FieldInput in{{0, 0, 0}, {200, 0}, 275, 150, 200, 0.0};
  // Standing 900 mm ahead of the centre (565 mm beyond the field's half
  // width): clear at 200 mm/s (L_p = 329 mm).
  Track standing{{900, 0}, {0, 0}, 0.0, 10, 1};
  // The same place closing in head-on at 200 mm/s: while the vehicle stops
  // (0.38 s + 1.33 s, 209 mm) it comes 342 mm nearer: 349 mm left, less than
  // the 335 mm half width + 100 mm track margin: a stop.
  Track coming{{900, 0}, {-200, 0}, 0.0, 10, 1};
  SonarView front;
  front.status = SonarStatus::kClear;
  front.mount.fov = 0.5236;
  const std::vector<SonarView> views{front};
  EXPECT_EQ(assess(cfg, in, {}, views, {standing}).verdict, SafetyAssessment::Verdict::kClear);
  EXPECT_EQ(assess(cfg, in, {}, views, {coming}).verdict, SafetyAssessment::Verdict::kStop);
  // One coming from behind is no reason to stop.
  Track behind{{-900, 0}, {400, 0}, 0.0, 10, 1};
  EXPECT_NE(assess(cfg, in, {}, views, {behind}).verdict, SafetyAssessment::Verdict::kStop);
  // At rest: the vehicle holds for what comes at it, not for what walks away.
  EXPECT_NE(approaching({coming}, {0, 0}, 0.0, 675, 6.0), nullptr);
  Track leaving{{1200, 0}, {200, 0}, 0.0, 10, 1};
  EXPECT_EQ(approaching({leaving}, {0, 0}, 0.0, 675, 6.0), nullptr);
}

TEST(ObstacleTracks, TheSecondEchoGivesAWalkersSpeedAtOnce) {
  // A walker closing in at 470 mm/s along the right sensor's axis: two echoes
  // 0.16 s apart already say so (from rest the filter needed ~6).
  ObstacleTracker tracker;
  const Vec2 axis{0, -1};
  tracker.observe({0, -1500}, 0.0, 0, axis);
  tracker.observe({0, -1500 + 0.16 * 470}, 0.16, 0, axis);
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_NEAR(tracker.tracks()[0].v.y, 470, 1.0);
  EXPECT_TRUE(tracker.moving().empty());  // not trusted before the third echo
  EXPECT_EQ(tracker.unconfirmed().size(), 1u);
  tracker.observe({0, -1500 + 0.32 * 470}, 0.32, 0, axis);
  EXPECT_EQ(tracker.moving().size(), 1u);
  EXPECT_TRUE(tracker.unconfirmed().empty());
}

TEST(ObstacleTracks, AMoverWhoseEchoStopsClosingInOrIsLostIsRememberedInItsLastMovingState) {
  // A trolley closes in head-on at 300 mm/s on the front sensor's axis until
  // its echo is 1 m away; then the cone sees only its edge passing beside
  // (the range stays), then nothing. At rest the vehicle must keep waiting:
  // the body comes on.
  ObstacleTracker tracker;
  const Vec2 axis{1, 0};
  double t = 0;
  for (int i = 0; i < 18; ++i, t += 0.16) {
    tracker.observe({std::round((1900.0 - 300.0 * t) / 10.0) * 10.0, 0}, t, 1, axis);
    tracker.update(t);
  }
  ASSERT_EQ(tracker.moving().size(), 1u);
  EXPECT_TRUE(tracker.out_of_view_movers().empty());  // still seen moving: a track
  const double last_moving = tracker.moving()[0].t;
  // The range stays at 1070 mm (after 800 mm of travel): the track slows below the threshold.
  for (int i = 0; i < 12; ++i, t += 0.16) {
    tracker.observe({1070, 0}, t, 1, axis);
    tracker.update(t);
  }
  EXPECT_TRUE(tracker.moving().empty());
  auto ghosts = tracker.out_of_view_movers();
  ASSERT_EQ(ghosts.size(), 1u);
  EXPECT_NEAR(ghosts[0].v.x, -300.0, 60.0);   // its moving velocity, not the decayed one
  EXPECT_LE(ghosts[0].t, last_moving + 0.5);  // the filter slows within a few readings
  // Extrapolated, it holds a vehicle standing 500 mm behind the sensor.
  EXPECT_NE(approaching(ghosts, {-500, 0}, t, 675, 3.0), nullptr);
  // Lost (no echo for the lifetime): still remembered, until lost_memory
  // after it was last seen moving.
  tracker.update(t + tracker.config().lifetime + 0.1);
  EXPECT_TRUE(tracker.tracks().empty());
  EXPECT_EQ(tracker.out_of_view_movers().size(), 1u);
  tracker.update(ghosts[0].t + tracker.config().lost_memory + 0.1);
  EXPECT_TRUE(tracker.out_of_view_movers().empty());
  // A standing object never leaves one.
  ObstacleTracker standing;
  for (int i = 0; i < 30; ++i) {
    standing.observe({1200, 0}, 0.16 * i, 1, axis);
    standing.update(0.16 * i);
  }
  standing.update(0.16 * 30 + standing.config().lifetime + 0.1);
  EXPECT_TRUE(standing.out_of_view_movers().empty());
  // Nor does a false mover that travels less than lost_min_travel (100 mm): a
  // range jump of 80 mm in two readings (a mover for a moment), then it stands.
  // A larger jump (the swinging cone onto a nearer face, 100-300 mm) is remembered
  // since the threshold is 100 mm: the price of not forgetting a trolley seen
  // moving only briefly (docs/safety.md "Obstacles out of view").
  for (const double jump : {80.0, 200.0}) {
    ObstacleTracker box;
    const double ranges[] = {1400,        1400,        1400,        1400 - jump / 2, 1400 - jump,
                             1400 - jump, 1400 - jump, 1400 - jump, 1400 - jump,     1400 - jump};
    bool was_moving = false;
    for (int i = 0; i < 10; ++i) {
      box.observe({ranges[i], 0}, 0.16 * i, 1, axis);
      box.update(0.16 * i);
      was_moving = was_moving || !box.moving().empty();
    }
    EXPECT_TRUE(was_moving) << jump;
    box.update(0.16 * 10 + box.config().lifetime + 0.1);
    EXPECT_EQ(box.out_of_view_movers().empty(), jump == 80.0) << jump;
  }
}

namespace {

/// An echo on the front sensor's axis (whole centimetres, a reading every 0.16 s) and the
/// tracker it feeds: `range` and `t` are the newest reading's.
struct AxisEcho {
  explicit AxisEcho(double from, TrackConfig cfg = {}) : tracker(cfg), range(from) {}
  ObstacleTracker tracker;
  double range, t = -0.16;
  /// `n` readings, the range changing at `rate` mm/s (< 0: coming on) from the newest.
  void readings(int n, double rate) {
    for (int i = 0; i < n; ++i) {
      if (t >= 0) range += 0.16 * rate;
      t += 0.16;
      tracker.observe({std::round(range / 10.0) * 10.0, 0}, t, 1, {1, 0});
      tracker.update(t);
    }
  }
  /// The tracker updated at `when` (no echo since the newest).
  void update(double when) { tracker.update(when); }
  /// No echo for reversed_unseen after the newest: the time then.
  double unseen() {
    const double u = t + tracker.config().reversed_unseen + 0.01;
    tracker.update(u);
    return u;
  }
};

}  // namespace

TEST(ObstacleTracks, AMoverSeenOnlyBrieflyThatLeavesEveryConeWhileMovingIsRemembered) {
  // A trolley coming on at 250 mm/s is seen by one cone for four readings (0.48 s) before it
  // passes into a blind sector: moving at its last echo, but less than lost_min_travel since
  // its track first moved. Still beside a vehicle stopped 1 m behind the sensor when the
  // track's lifetime ends: it must not be forgotten then (head-on seed 39 resumed into it).
  AxisEcho trolley(900);
  trolley.readings(4, -250);
  const ObstacleTracker& tracker = trolley.tracker;
  ASSERT_EQ(tracker.moving().size(), 1u);
  const Track seen = tracker.moving()[0];
  EXPECT_LT((seen.moving_p - seen.moving_from).norm(), tracker.config().lost_min_travel);
  const double last = trolley.t;
  // Lost: remembered in its last moving state, which comes on towards the vehicle.
  trolley.update(last + tracker.config().lifetime + 0.1);
  EXPECT_TRUE(tracker.tracks().empty());
  const auto ghosts = tracker.out_of_view_movers();
  ASSERT_EQ(ghosts.size(), 1u);
  EXPECT_LT(ghosts[0].v.x, -150.0);
  EXPECT_NE(approaching(ghosts, {-1000, 0}, last + tracker.config().lifetime + 0.1, 675, 3.0),
            nullptr);
  // For brief_lost_memory after its last echo, not lost_memory: a few echoes' velocity.
  trolley.update(last + tracker.config().brief_lost_memory - 0.1);
  EXPECT_EQ(tracker.out_of_view_movers().size(), 1u);
  trolley.update(last + tracker.config().brief_lost_memory + 0.1);
  EXPECT_TRUE(tracker.out_of_view_movers().empty());
  // One that stood again before it was lost (a standing object's jump): forgotten.
  AxisEcho box(1400);
  box.readings(4, -250);
  box.readings(12, 0);
  ASSERT_TRUE(box.tracker.moving().empty());
  box.update(box.t + box.tracker.config().lifetime + 0.1);
  EXPECT_TRUE(box.tracker.out_of_view_movers().empty());
}

TEST(ObstacleTracks, AMoverWhoseEchoRecedesAsItPassesBesideIsRememberedComingOn) {
  // A trolley closes in head-on at 300 mm/s on the front sensor's axis until its
  // echo is 1 m away; then, passing beside, the cone sees its flank and the nearest
  // echo recedes at 150 mm/s, then none comes: a track "moving away", whose own
  // extrapolation lets a vehicle at rest 500 mm behind the sensor go. Its last state
  // coming on holds it.
  AxisEcho trolley(1900);
  trolley.readings(18, -300);
  const double last_coming = trolley.t;
  trolley.readings(10, 150);
  const ObstacleTracker& tracker = trolley.tracker;
  ASSERT_EQ(tracker.moving().size(), 1u);
  EXPECT_GT(tracker.moving()[0].v.x, 100.0);  // the reading: away
  EXPECT_EQ(approaching(tracker.moving(), {-500, 0}, trolley.t, 675, 3.0), nullptr);
  // Still seen receding, it walks on (a person who crossed): no memory of it coming on.
  EXPECT_TRUE(tracker.out_of_view_movers().empty());
  // No echo for two sonar cycles: out of view, remembered coming on.
  const double unseen = trolley.unseen();
  auto ghosts = tracker.out_of_view_movers();
  ASSERT_EQ(ghosts.size(), 1u);
  EXPECT_NEAR(ghosts[0].v.x, -300.0, 60.0);
  EXPECT_LE(ghosts[0].t, last_coming + 0.5);  // where it last came on, not where it receded
  EXPECT_NE(approaching(ghosts, {-500, 0}, unseen, 675, 3.0), nullptr);
  // Bounded: receding echoes do not renew it; lost_memory after it last came on, gone.
  while (trolley.t < ghosts[0].t + tracker.config().lost_memory + 0.2) trolley.readings(1, 150);
  trolley.unseen();
  EXPECT_TRUE(tracker.out_of_view_movers().empty());
  // A person crossing the cone comes on only while their disc enters it (here 240 mm):
  // receding, then unseen, they walked on.
  AxisEcho crossing(1500);
  crossing.readings(6, -300);
  crossing.readings(6, 150);
  crossing.unseen();
  ASSERT_EQ(crossing.tracker.moving().size(), 1u);
  EXPECT_TRUE(crossing.tracker.out_of_view_movers().empty());
  // A reading away faster than any coming on is the motion itself (a walker who came on
  // 600 mm and turned back): it is followed, not held against.
  AxisEcho back(1900);
  back.readings(20, -200);
  back.readings(12, 600);
  back.unseen();
  EXPECT_TRUE(back.tracker.out_of_view_movers().empty());
  // Without the rule (TrackConfig::hold_reversed) the trolley, receding and unseen, holds
  // nothing: the vehicle resumed into it.
  TrackConfig before;
  before.hold_reversed = false;
  AxisEcho released(1900, before);
  released.readings(18, -300);
  released.readings(10, 150);
  released.unseen();
  EXPECT_TRUE(released.tracker.out_of_view_movers().empty());
}

TEST(ObstacleTracks, APersonStandingThenWalkingAtTheSensorHasItsSpeedAfterTwoSteps) {
  // Seen standing 1500 mm away for 3 s (noisy, whole centimetres), then
  // walking at it at 1.2 m/s: 190 mm per reading. The filter alone read
  // ~300 mm/s after the first step and ~690 after the second (the stop then
  // comes late: 1.2 m/s is 0.19 m per reading); two nearer steps in a row
  // take the two-point rate.
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    ObstacleTracker tracker;
    const Vec2 axis{1, 0};
    std::uint32_t noise = seed * 2654435761u;
    auto range = [&](double r) {
      noise = noise * 1664525u + 1013904223u;
      const double jitter = 20.0 * (static_cast<double>(noise >> 8) / (1u << 24) - 0.5);
      return std::round((r + jitter) / 10.0) * 10.0;
    };
    double t = 0;
    for (int i = 0; i < 19; ++i, t += 0.16) tracker.observe({range(1500), 0}, t, 1, axis);
    ASSERT_TRUE(tracker.moving().empty()) << "seed " << seed;
    for (int i = 1; i <= 2; ++i, t += 0.16)
      tracker.observe({range(1500 - 190.0 * i), 0}, t, 1, axis);
    ASSERT_EQ(tracker.moving().size(), 1u) << "seed " << seed;
    EXPECT_NEAR(tracker.moving()[0].v.x, -1200, 250) << "seed " << seed;
  }
}

TEST(SafetyField, ANewlySeenObjectNearTheWayStopsTheVehicleAFarOrBehindOneDoesNot) {
  SafetyFieldConfig cfg;
  // 200 mm/s braking at the protective 500 mm/s^2: 0.78 s and 116 mm to rest;
  // a walker at 500 mm/s covers 390 mm meanwhile: an echo within 390 + 335 +
  // 100 = 825 mm of the way to rest (ahead of the centre) is a stop.
  FieldInput in{{0, 0, 0}, {200, 0}, 275, 500, 200, 0.0};
  SonarView right;
  right.status = SonarStatus::kClear;
  right.mount.fov = 0.5236;
  right.mount.mount = {0, -180, -std::numbers::pi / 2};
  const std::vector<SonarView> views{right};
  const auto at = [](Vec2 p) { return Track{p, {0, 0}, 0.0, 1, 0}; };
  using V = SafetyAssessment::Verdict;
  const SafetyAssessment near = assess(cfg, in, {}, views, {}, {at({300, -750})});
  EXPECT_EQ(near.verdict, V::kStop);
  // Said as such: the engine waits longer for it before a detour (a person crossing).
  EXPECT_TRUE(near.new_object);
  EXPECT_EQ(assess(cfg, in, {}, views, {}, {at({300, -900})}).verdict, V::kClear);
  EXPECT_EQ(assess(cfg, in, {}, views, {}, {at({-100, -500})}).verdict, V::kClear);
  // At rest nothing is assessed.
  in.velocity = {0, 0};
  EXPECT_EQ(assess(cfg, in, {}, views, {}, {at({300, -500})}).verdict, V::kClear);
}

TEST(ObstacleLayer, ANewEchoBesideAnOlderOneIsAKnownObjectNotANewOne) {
  ObstacleLayer layer(front_and_right(), {}, {});
  // The front sensor sees a box 800 mm ahead for a second; then the vehicle
  // stands beside it and the right sensor sees its side: known. A second
  // object far from the box is new.
  const auto pose = [](double t) { return t < 1.0 ? Pose2{0, 0, 0} : Pose2{1000, 300, 0}; };
  for (int i = 0; i < 6; ++i)
    layer.add_report(0.16 * i, {{SonarReading::Kind::kRange, 800, 0}, {}}, pose);
  EXPECT_TRUE(layer.new_objects(0.5, 300).empty());
  layer.add_report(1.2, {{}, {SonarReading::Kind::kRange, 80, 0}}, pose);
  EXPECT_TRUE(layer.new_objects(0.5, 300).empty());
  layer.add_report(1.4, {{}, {SonarReading::Kind::kRange, 1500, 0}}, pose);
  EXPECT_EQ(layer.new_objects(0.5, 300).size(), 1u);
}

TEST(ObstacleLayer, AnEchoWhereAnObjectAgedOutUnseenIsKnownForTheMemory) {
  // The front sensor sees a box 800 mm ahead; the vehicle then stands beside
  // it, the box in no cone, until its points have aged out (a blind sector).
  // The right sensor's first echo of it later is the known box, not a new
  // walker, while the memory lasts; without the memory it is new.
  const auto pose = [](double t) { return t < 1.0 ? Pose2{0, 0, 0} : Pose2{1000, 300, 0}; };
  for (double memory : {10.0, 0.0}) {
    ObstacleLayerConfig cfg;
    cfg.known_memory = memory;
    ObstacleLayer layer(front_and_right(), cfg, {});
    for (int i = 0; i < 6; ++i)
      layer.add_report(0.16 * i, {{SonarReading::Kind::kRange, 800, 0}, {}}, pose);
    layer.update(4.0, pose(4.0));
    ASSERT_TRUE(layer.points().empty());
    layer.add_report(4.1, {{}, {SonarReading::Kind::kRange, 80, 0}}, pose);
    EXPECT_EQ(layer.new_objects(0.5, 300).size(), memory > 0 ? 0u : 1u) << memory;
  }
}

TEST(ObstacleLayer, WhatStoodAndLeftEveryConeUnseenIsRememberedUntilSeenFree) {
  // A box 800 mm ahead, seen for 1.3 s; then the vehicle stands 1.6 m to the left
  // of it, looking away (no cone sees it) until its points have aged out.
  const auto pose = [](double t) { return t < 1.5 ? Pose2{0, 0, 0} : Pose2{0, 1600, 0}; };
  auto sees_the_box = [&](ObstacleLayer& layer) {
    for (int i = 0; i <= 8; ++i)
      layer.add_report(0.16 * i, {{SonarReading::Kind::kRange, 800, 0}, {}}, pose);
  };
  ObstacleLayer layer(front_and_right(), {}, {});
  sees_the_box(layer);
  layer.update(4.0, pose(4.0));
  ASSERT_TRUE(layer.points().empty());
  ASSERT_EQ(layer.unseen().size(), 7u * 9u);
  for (const auto& q : layer.unseen()) EXPECT_NEAR((q.p - Vec2{200, 0}).norm(), 800, 1e-6);
  // Until a cone sees its place free: the front one again, from where it stood.
  const auto back = [](double) { return Pose2{0, 0, 0}; };
  layer.add_report(4.2, {{SonarReading::Kind::kNoEcho, 0, 0}, {}}, back);
  EXPECT_TRUE(layer.unseen().empty());
  // Or for known_memory.
  ObstacleLayer forgets(front_and_right(), {}, {});
  sees_the_box(forgets);
  forgets.update(1.28 + forgets.config().known_memory - 0.01, pose(4.0));
  EXPECT_FALSE(forgets.unseen().empty());
  forgets.update(1.28 + forgets.config().known_memory + 0.01, pose(4.0));
  EXPECT_TRUE(forgets.unseen().empty());
}

TEST(ObstacleLayer, ABoxSeenTwiceBeforeItLeftEveryConeIsRememberedToo) {
  // The box-late case: a box put down ahead is seen by two readings, then the
  // vehicle's turn puts it into a blind sector. Nothing says it moved: it is
  // still there (before, a second of sightings was needed, and the vehicle
  // resumed into the forgotten box: `mecanum sim` seeds 3 and 18 of 1-28).
  const auto pose = [](double t) { return t < 0.5 ? Pose2{0, 0, 0} : Pose2{0, 1600, 0}; };
  ObstacleLayer layer(front_and_right(), {}, {});
  for (int i = 0; i < 2; ++i)
    layer.add_report(0.16 * i, {{SonarReading::Kind::kRange, 800, 0}, {}}, pose);
  layer.update(4.0, pose(4.0));
  ASSERT_TRUE(layer.points().empty());
  ASSERT_FALSE(layer.unseen().empty());
  for (const auto& q : layer.unseen()) EXPECT_NEAR((q.p - Vec2{200, 0}).norm(), 800, 1e-6);
}

TEST(ObstacleLayer, AWalkersTrailIsNotRememberedAsStanding) {
  // Someone walks towards the vehicle at 0.3 m/s (its echo 48 mm nearer each
  // reading), then the vehicle stands 2 m aside, looking away: its track moved,
  // so none of its echoes' arcs is remembered, the first ones (before the track
  // was known to move) neither.
  const auto pose = [](double t) { return t < 2.0 ? Pose2{0, 0, 0} : Pose2{0, 2000, 0}; };
  ObstacleLayer layer(front_and_right(), {}, {});
  for (int i = 0; i <= 10; ++i)
    layer.add_report(0.16 * i, {{SonarReading::Kind::kRange, 1500.0 - 48.0 * i, 0}, {}}, pose);
  layer.update(5.0, pose(5.0));
  ASSERT_TRUE(layer.points().empty());
  EXPECT_TRUE(layer.unseen().empty());
}

TEST(HeadingSweep, TheHeadingSwingsWithSpeedAndKeepsThePlannedOneAtRest) {
  HeadingSweepConfig cfg;
  TrajectoryState ref;
  ref.pose = {0, 0, 0.3};
  // At rest: the planned heading, exactly.
  EXPECT_EQ(sweep_heading(cfg, ref, 0.75).pose.phi, 0.3);
  ref.velocity = {200, 0, 0};
  double most = 0;
  for (double t = 0; t < cfg.period; t += 0.01) {
    const TrajectoryState s = sweep_heading(cfg, ref, t);
    most = std::max(most, std::abs(s.pose.phi - 0.3));
    // omega is the derivative of the swing (finite difference).
    const double d = (sweep_heading(cfg, ref, t + 1e-5).pose.phi - s.pose.phi) / 1e-5;
    EXPECT_NEAR(s.velocity.omega, d, 1e-3);
    EXPECT_LE(std::abs(s.acceleration.omega), 2.5);  // within the shipped alpha
  }
  EXPECT_NEAR(most, cfg.amplitude, 1e-3);
  // Slower than full_speed: proportionally less.
  ref.velocity = {75, 0, 0};
  EXPECT_NEAR(sweep_heading(cfg, ref, cfg.period / 4).pose.phi - 0.3, cfg.amplitude / 2, 1e-9);
  // A scene that turns slowly gets a smaller swing: its alpha is kept.
  ref.velocity = {200, 0, 0};
  for (double t = 0; t < cfg.period; t += 0.05)
    EXPECT_LE(std::abs(sweep_heading(cfg, ref, t, 3.0, 1.0).acceleration.omega), 1.0);
  // Near the goal it fades out: none within settle_distance, so docking starts on
  // the planned heading; half way through the fade, half the swing.
  EXPECT_EQ(sweep_heading(cfg, ref, 0.75, 0, 0, Vec2{90, 0}).pose.phi, 0.3);
  EXPECT_NEAR(
      sweep_heading(cfg, ref, 0.75, 0, 0, Vec2{cfg.settle_distance + cfg.fade_distance / 2, 0})
              .pose.phi -
          0.3,
      cfg.amplitude / 2, 1e-9);
  cfg.enabled = false;
  EXPECT_EQ(sweep_heading(cfg, ref, 0.75).pose.phi, 0.3);
}

namespace {

/// The kit's four sensors, each seeing unless its address is in `dead`.
std::vector<SonarView> kit_views(std::initializer_list<std::uint8_t> dead) {
  std::vector<SonarView> views;
  for (const SonarMount& m : default_sonars()) {
    SonarView v;
    v.mount = m;
    v.status = std::find(dead.begin(), dead.end(), m.address) != dead.end() ? SonarStatus::kStale
                                                                            : SonarStatus::kClear;
    views.push_back(v);
  }
  return views;
}

/// Bearings (deg, off the planned heading, within +-100) that no seeing cone
/// covers at any time of one period of the shape's swing, sampled every 0.01 s.
/// The swing is taken from sweep_heading itself (the shipped rotation limits).
int unseen_bearings(const std::vector<SonarView>& views, const SweepShape& shape) {
  const HeadingSweepConfig cfg;
  TrajectoryState ref;
  ref.velocity = {200, 0, 0};
  int unseen = 0;
  for (int b = -100; b <= 100; ++b) {
    bool seen = false;
    for (double t = 0; t < cfg.period && !seen; t += 0.01) {
      const double psi = sweep_heading(cfg, ref, t, 3.0, 2.5, {}, {shape, shape, 0.0}).pose.phi;
      for (const SonarView& v : views)
        seen = seen || (v.sees() &&
                        std::abs(angle_diff(b * std::numbers::pi / 180, psi + v.mount.mount.phi)) <=
                            0.5 * v.mount.fov);
    }
    unseen += seen ? 0 : 1;
  }
  return unseen;
}

}  // namespace

TEST(HeadingSweep, ADeadSideSensorTurnsTheSwingTowardsItsSide) {
  const HeadingSweepConfig cfg;
  // Every sensor sees: the normal swing, which leaves nothing in front unseen.
  EXPECT_EQ(choose_sweep(cfg, kit_views({})), cfg.normal());
  EXPECT_EQ(unseen_bearings(kit_views({}), cfg.normal()), 0);
  // The left one (0x13) dead: the normal swing leaves 45-100 deg on the left
  // unseen, where a person crossing from the left comes from.
  EXPECT_GT(unseen_bearings(kit_views({0x13}), cfg.normal()), 50);
  const SweepShape left = choose_sweep(cfg, kit_views({0x13}), 3.0, 2.5);
  EXPECT_GT(left.centre, 0.5);
  EXPECT_EQ(unseen_bearings(kit_views({0x13}), left), 0);
  // The right one: the mirror image.
  const SweepShape right = choose_sweep(cfg, kit_views({0x11}), 3.0, 2.5);
  EXPECT_NEAR(right.centre, -left.centre, 1e-12);
  EXPECT_EQ(unseen_bearings(kit_views({0x11}), right), 0);
  // The rear one sees nothing in front: no change.
  EXPECT_EQ(choose_sweep(cfg, kit_views({0x14})), cfg.normal());
  // Nothing seeing at all (before the first report): no change either.
  EXPECT_EQ(choose_sweep(cfg, kit_views({0x11, 0x12, 0x13, 0x14})), cfg.normal());
  HeadingSweepConfig off = cfg;
  off.follow_dead_sensors = false;
  EXPECT_EQ(choose_sweep(off, kit_views({0x13})), cfg.normal());
}

// A dead sensor where the vehicle goes (front, driving forward) is no gap a swing
// covers: the whole heading turns (HeadingTurn), at rest too, and the swing is
// chosen for the turned cones - never one that swings the travel into a sector
// whose sensor does not see.
TEST(HeadingSweep, ATurnedHeadingTurnsTheConesAndNeverSwingsTravelIntoADeadSector) {
  const HeadingSweepConfig cfg;
  const double pi = std::numbers::pi;
  auto turned_views = [](std::vector<SonarView> views, double turn) {
    for (SonarView& v : views) v.mount.mount.phi += turn;
    return views;
  };
  // The travel direction in the vehicle frame stays in seeing sectors over a period.
  auto travel_seen = [&](const std::vector<SonarView>& views, const SweepShape& shape,
                         double turn) {
    TrajectoryState ref;
    ref.velocity = {200, 0, 0};
    for (double t = 0; t < cfg.period; t += 0.01) {
      const double psi = sweep_heading(cfg, ref, t, 3.0, 2.5, {}, {shape, shape, 0.0},
                                       HeadingTurn{turn, turn, 0.0, {}})
                             .pose.phi;
      if (!responsible_sonar(views, -psi)->sees()) return false;
    }
    return true;
  };
  // Front dead, turned by pi: the rear cone looks ahead, the swing is the usual one and
  // leaves nothing within +-100 deg unseen (the dead one looks back).
  const std::vector<SonarView> front = kit_views({0x12});
  const SweepShape s = choose_sweep(cfg, front, 3.0, 2.5, pi);
  EXPECT_EQ(s, cfg.normal());
  EXPECT_EQ(unseen_bearings(turned_views(front, pi), s), 0);
  EXPECT_TRUE(travel_seen(front, s, pi));
  // Not turned: the usual swing drives into the dead front sector; the chosen one (a
  // side one ahead) does not at full speed, but the swing grows with speed from none at
  // rest, so starting and stopping would: the engine turns the whole heading instead.
  EXPECT_FALSE(travel_seen(front, cfg.normal(), 0.0));
  const SweepShape unturned = choose_sweep(cfg, front, 3.0, 2.5, 0.0);
  EXPECT_NEAR(std::abs(unturned.centre), 0.5 * pi, 1e-12);
  EXPECT_TRUE(travel_seen(front, unturned, 0.0));
  // Front and rear dead, turned by pi/2 (a side one ahead): a swing towards the dead
  // sides would swing the travel into them; whatever is chosen keeps it seen.
  const std::vector<SonarView> both = kit_views({0x12, 0x14});
  for (const double turn : {0.5 * pi, -0.5 * pi}) {
    const SweepShape b = choose_sweep(cfg, both, 3.0, 2.5, turn);
    EXPECT_TRUE(travel_seen(both, b, turn)) << turn << " centre " << b.centre;
  }
  // The left one dead: the swing towards it keeps the travel seen (front or right).
  const std::vector<SonarView> left = kit_views({0x13});
  EXPECT_TRUE(travel_seen(left, choose_sweep(cfg, left, 3.0, 2.5), 0.0));
}

// A turn on the spot: every wheel runs at omega (half base + half span) = 300 omega mm/s
// on the kit, so 600 mm/s leave 2 rad/s, and 90 % of them (what plans from rest may ask)
// 1.8 - below the shipped scenes' 3 rad/s. The jerk is the scene's rotation jerk.
TEST(HeadingSweep, ATurnRunsAtTheSceneRotationLimitsAndWhatTheWheelsGiveOnTheSpot) {
  const MecanumConfig kit = MecanumConfig::nexus_vendor();
  Limits scene;  // 3 rad/s, 2.5 rad/s^2, no jerk
  AxisLimits lim = turn_limits(scene, kit, 0.9);
  EXPECT_NEAR(lim.v, 0.9 * 600.0 / 300.0, 1e-9);
  EXPECT_EQ(lim.a, 2.5);
  EXPECT_EQ(lim.j, 0.0);
  scene.omega = 1.0;
  EXPECT_EQ(turn_limits(scene, kit, 0.9).v, 1.0);
  scene.jerk = 600.0;  // the same ramp time as the translation's: alpha jerk / a
  EXPECT_NEAR(turn_limits(scene, kit, 0.9).j, 2.5 * 600.0 / 150.0, 1e-9);
  MecanumConfig wide = kit;
  wide.half_base = wide.half_span = 300.0;  // twice the lever: half the rate
  scene = Limits{};
  EXPECT_NEAR(turn_limits(scene, wide, 0.9).v, 0.9 * 600.0 / 600.0, 1e-9);
}

TEST(HeadingSweep, ATurnOfTheHeadingAtRestIsTimeOptimalWithinItsLimits) {
  const HeadingSweepConfig cfg;
  const double pi = std::numbers::pi;
  // The kit's turn limits at the shipped scene limits: 1.8 rad/s, 2.5 rad/s^2, no jerk.
  // A trapezoid: pi / 1.8 + 1.8 / 2.5 = 2.47 s (the smootherstep of before took 3 s).
  const AxisLimits lim{1.8, 2.5, 0.0};
  const HeadingTurn turn = make_turn(0.0, pi, 10.0, lim);
  const double T = pi / 1.8 + 1.8 / 2.5;
  EXPECT_NEAR(turn.duration(), T, 1e-9);
  TrajectoryState rest;  // at rest: no swing, but the turn
  rest.pose = {100, 200, 0.3};
  EXPECT_EQ(sweep_heading(cfg, rest, 9.0, 3.0, 2.5, {}, {}, turn).pose.phi, 0.3);
  EXPECT_NEAR(sweep_heading(cfg, rest, 10.0 + T, 3.0, 2.5, {}, {}, turn).pose.phi, 0.3 + pi, 1e-9);
  EXPECT_NEAR(sweep_heading(cfg, rest, 10.0 + 0.5 * T, 3.0, 2.5, {}, {}, turn).pose.phi,
              0.3 + 0.5 * pi, 1e-9);
  const double h = 1e-5;
  double peak = 0;
  for (double t = 9.5; t < 10.0 + T + 0.5; t += 0.01) {
    const TrajectoryState s = sweep_heading(cfg, rest, t, 3.0, 2.5, {}, {}, turn);
    const TrajectoryState n = sweep_heading(cfg, rest, t + h, 3.0, 2.5, {}, {}, turn);
    EXPECT_EQ(s.pose.position(), rest.pose.position());
    // The rate is continuous and the heading's derivative; the acceleration steps (a
    // trapezoid, as the scene's rotation without a jerk limit).
    EXPECT_NEAR(s.velocity.omega, (n.pose.phi - s.pose.phi) / h, 1e-3) << t;
    EXPECT_LE(std::abs(s.velocity.omega), 1.8 + 1e-9) << t;
    EXPECT_LE(std::abs(s.acceleration.omega), 2.5 + 1e-9) << t;
    peak = std::max(peak, s.velocity.omega);
    const TurnState k = turn_at(turn, t);
    EXPECT_NEAR(k.angle, s.pose.phi - 0.3, 1e-12);
  }
  EXPECT_NEAR(peak, 1.8, 1e-9);
  // None: no motion, the turn's `to` at once.
  EXPECT_EQ(make_turn(0.4, 0.4, 1.0, lim).duration(), 0.0);
  EXPECT_EQ(turn_at(make_turn(0.4, 0.4, 1.0, lim), 5.0).angle, 0.4);
  EXPECT_EQ(turn_at(HeadingTurn{}, 5.0).angle, 0.0);
}

TEST(HeadingSweep, ATurnTakesAsLongAsTheRotationLimitsNeedAndNoLonger) {
  const double pi = std::numbers::pi;
  for (const AxisLimits& lim : std::vector<AxisLimits>{
           {1.0, 1.0, 0.0}, {0.5, 3.0, 0.0}, {3.0, 0.3, 0.0}, {1.8, 2.5, 10.0}, {1.0, 1.0, 2.0}}) {
    for (const double d : {pi, -0.5 * pi, 0.05}) {
      const HeadingTurn turn = make_turn(0.2, 0.2 + d, 1.0, lim);
      double omega = 0, alpha = 0, jerk = 0, prev_accel = 0;
      const double dt = 1e-3;
      for (double t = 0.5; t < turn.end() + 0.5; t += dt) {
        const TurnState k = turn_at(turn, t);
        omega = std::max(omega, std::abs(k.rate));
        alpha = std::max(alpha, std::abs(k.accel));
        if (lim.j > 0) jerk = std::max(jerk, std::abs(k.accel - prev_accel) / dt);
        prev_accel = k.accel;
      }
      const std::string ctx = fmt::format("limits {} {} {}, turn {}", lim.v, lim.a, lim.j, d);
      EXPECT_NEAR(turn_at(turn, turn.end()).angle, 0.2 + d, 1e-9) << ctx;
      EXPECT_EQ(turn_at(turn, turn.end() + 1.0).rate, 0.0) << ctx;
      EXPECT_LE(omega, lim.v * (1 + 1e-9)) << ctx;
      EXPECT_LE(alpha, lim.a * (1 + 1e-9)) << ctx;
      if (lim.j > 0) {
        EXPECT_LE(jerk, lim.j * (1 + 1e-3)) << ctx;
      } else {
        // The trapezoid's (or triangle's) closed form, from the limits alone.
        const double D = std::abs(d);
        const double T =
            D >= lim.v * lim.v / lim.a ? D / lim.v + lim.v / lim.a : 2.0 * std::sqrt(D / lim.a);
        EXPECT_NEAR(turn.duration(), T, 1e-9) << ctx;
      }
      // No slower than it must: some limit is reached.
      EXPECT_TRUE(omega > 0.999 * lim.v || alpha > 0.999 * lim.a ||
                  (lim.j > 0 && jerk > 0.99 * lim.j))
          << ctx;
    }
  }
}

TEST(HeadingSweep, AChangeOfShapeBlendsInWithoutAJump) {
  const HeadingSweepConfig cfg;
  const SweepShape left = choose_sweep(cfg, kit_views({0x13}), 3.0, 2.5);
  const SweepSchedule change{cfg.normal(), left, 10.0};
  TrajectoryState ref;
  ref.velocity = {200, 0, 0};
  // Before the change: the normal swing; after change_time: the new one.
  EXPECT_EQ(sweep_heading(cfg, ref, 9.0, 3.0, 2.5, {}, change).pose.phi,
            sweep_heading(cfg, ref, 9.0, 3.0, 2.5).pose.phi);
  const SweepSchedule settled{left, left, 0.0};
  EXPECT_NEAR(sweep_heading(cfg, ref, 13.5, 3.0, 2.5, {}, change).pose.phi,
              sweep_heading(cfg, ref, 13.5, 3.0, 2.5, {}, settled).pose.phi, 1e-12);
  // Through it: omega is the heading's derivative, alpha its rate; omega within
  // half the shipped 3 rad/s, alpha within the shipped 2.5 rad/s^2, each plus the
  // centre's move at smootherstep's steepest (1.875 / T and 5.77 / T^2 times the
  // move) and a little for the amplitude's.
  const double move = std::abs(left.centre), T = cfg.change_time;
  const double h = 1e-5;
  for (double t = 9.5; t < 14.0; t += 0.01) {
    const TrajectoryState s = sweep_heading(cfg, ref, t, 3.0, 2.5, {}, change);
    const TrajectoryState n = sweep_heading(cfg, ref, t + h, 3.0, 2.5, {}, change);
    EXPECT_NEAR(s.velocity.omega, (n.pose.phi - s.pose.phi) / h, 1e-3) << t;
    EXPECT_NEAR(s.acceleration.omega, (n.velocity.omega - s.velocity.omega) / h, 1e-2) << t;
    EXPECT_LE(std::abs(s.velocity.omega), 1.5 + 1.875 * move / T + 0.05) << t;
    EXPECT_LE(std::abs(s.acceleration.omega), 2.5 + 5.77 * move / (T * T) + 0.1) << t;
  }
}

// A standing object beside the way ahead, on the bearings from which a person stepping
// out keeps a constant bearing onto the vehicle, is watched by the side cone: the heading
// holds turned away from it so that the side cone's axis comes attention_angle nearer the
// travel while the front cone still sees the travel (docs/safety.md "Attention").
TEST(HeadingSweep, AStandingObjectBesideTheWayAheadIsWatchedByTheSideCone) {
  const HeadingSweepConfig cfg;
  const double deg = std::numbers::pi / 180;
  TrajectoryState ref;
  ref.pose = {0, 0, 0};
  ref.velocity = {200, 0, 0};
  auto at_bearing = [](double b_deg, double range) {
    const double b = b_deg * std::numbers::pi / 180;
    return std::vector<ObstaclePoint>{{{range * std::cos(b), range * std::sin(b)}, 0.0}};
  };
  const std::vector<SonarView> all = kit_views({});
  // On the right, 68 deg off the travel, 1.5 m away: turned left by attention_angle.
  const auto right = attention_offset(cfg, ref, 0.0, all, at_bearing(-68, 1500));
  ASSERT_TRUE(right.has_value());
  EXPECT_NEAR(right->offset, cfg.attention_angle, 1e-12);
  // With that turn, the right cone (the watcher) sees the object and the front cone the
  // travel.
  const SonarView& watcher = all[right->watcher];
  EXPECT_EQ(watcher.mount.address, 0x11);
  EXPECT_EQ(right->side, -1);
  const SonarView& front = all[1];
  ASSERT_EQ(front.mount.address, 0x12);
  EXPECT_LT(std::abs(angle_diff(0.0, right->offset + front.mount.mount.phi)),
            0.5 * front.mount.fov);
  EXPECT_LT(std::abs(angle_diff(-68 * deg, right->offset + watcher.mount.mount.phi)),
            0.5 * watcher.mount.fov);
  // The mirror image on the left.
  const auto left = attention_offset(cfg, ref, 0.0, all, at_bearing(68, 1500));
  ASSERT_TRUE(left.has_value());
  EXPECT_NEAR(left->offset, -cfg.attention_angle, 1e-12);
  EXPECT_EQ(all[left->watcher].mount.address, 0x13);
  EXPECT_EQ(left->side, 1);
  // Ahead (the front cone's and the swing's), behind, or out of range: none.
  EXPECT_FALSE(attention_offset(cfg, ref, 0.0, all, at_bearing(30, 1500)));
  EXPECT_FALSE(attention_offset(cfg, ref, 0.0, all, at_bearing(-130, 1500)));
  EXPECT_FALSE(attention_offset(cfg, ref, 0.0, all, at_bearing(-68, 3500)));
  // At rest: none (nothing to step in front of).
  TrajectoryState rest = ref;
  rest.velocity = {};
  EXPECT_FALSE(attention_offset(cfg, rest, 0.0, all, at_bearing(-68, 1500)));
  // The right sensor does not see: it cannot watch; the front one does not: the travel
  // must stay where the swing and the fields want it.
  EXPECT_FALSE(attention_offset(cfg, ref, 0.0, kit_views({0x11}), at_bearing(-68, 1500)));
  EXPECT_FALSE(attention_offset(cfg, ref, 0.0, kit_views({0x12}), at_bearing(-68, 1500)));
  // Driving diagonally (45 deg off the heading) the swing is what lets a cone see the
  // travel at all: no attention.
  TrajectoryState diag = ref;
  diag.velocity = {141, 141, 0};
  EXPECT_FALSE(attention_offset(cfg, diag, 0.0, all, at_bearing(45 - 68, 1500)));
  // The travel 10 deg off the front axis: the turn takes that out too, so the travel
  // lies attention_angle off the front cone's axis again.
  TrajectoryState off = ref;
  off.velocity = {200 * std::cos(10 * deg), 200 * std::sin(10 * deg), 0};
  const auto o = attention_offset(cfg, off, 0.0, all, at_bearing(10 - 68, 1500));
  ASSERT_TRUE(o.has_value());
  EXPECT_NEAR(o->offset, 10 * deg + cfg.attention_angle, 1e-12);
  // The heading turned by pi (rear sensor ahead): the cones turn with it.
  const auto turned = attention_offset(cfg, ref, std::numbers::pi, all, at_bearing(-68, 1500));
  ASSERT_TRUE(turned.has_value());
  EXPECT_NEAR(turned->offset, cfg.attention_angle, 1e-9);
  EXPECT_EQ(all[turned->watcher].mount.address, 0x13);  // the left one looks right now
  HeadingSweepConfig none = cfg;
  none.attention = false;
  EXPECT_FALSE(attention_offset(none, ref, 0.0, all, at_bearing(-68, 1500)));
}

// The swing blends into the held offset and back without a jump: omega and alpha are
// the heading's derivatives, within the shipped limits plus the blend's own.
TEST(HeadingSweep, AttentionBlendsInAndOutWithoutAJump) {
  const HeadingSweepConfig cfg;
  TrajectoryState ref;
  ref.velocity = {200, 0, 0};
  const double H = cfg.attention_angle, T = cfg.attention_blend, h = 1e-5;
  for (const bool on : {true, false}) {
    const Attention a{H, on, 10.0};
    // Settled: the held offset exactly (on), or the swing (off).
    EXPECT_NEAR(sweep_heading(cfg, ref, 10.0 + T + 0.3, 3.0, 2.5, {}, {}, {}, a).pose.phi,
                on ? H : sweep_heading(cfg, ref, 10.0 + T + 0.3, 3.0, 2.5).pose.phi, 1e-12);
    for (double t = 9.5; t < 10.0 + T + 1.0; t += 0.01) {
      const TrajectoryState s = sweep_heading(cfg, ref, t, 3.0, 2.5, {}, {}, {}, a);
      const TrajectoryState n = sweep_heading(cfg, ref, t + h, 3.0, 2.5, {}, {}, {}, a);
      EXPECT_NEAR(s.velocity.omega, (n.pose.phi - s.pose.phi) / h, 1e-3) << t;
      EXPECT_NEAR(s.acceleration.omega, (n.velocity.omega - s.velocity.omega) / h, 1e-2) << t;
      // The swing's own (1.1 rad/s, 2.3 rad/s^2) and the blend's across it: within half the
      // shipped omega, but alpha up to 4.2 rad/s^2 at the worst phase (docs/safety.md
      // "Attention": the blend is short so that a walker that leaves the watched cone is
      // swept for again soon; the firmware's wheel ramp clips the excess).
      EXPECT_LE(std::abs(s.velocity.omega), 1.5) << t;
      EXPECT_LE(std::abs(s.acceleration.omega), 4.3) << t;
    }
  }
  // At rest nothing: the planned heading.
  TrajectoryState rest;
  EXPECT_EQ(sweep_heading(cfg, rest, 12.0, 3.0, 2.5, {}, {}, {}, {H, true, 10.0}).pose.phi, 0.0);
}
