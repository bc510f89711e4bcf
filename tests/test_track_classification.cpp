// Property harness for the obstacle tracks' classification (issue 11): do
// standing objects seen by turning / translating cones stay "standing", and do
// walkers become moving tracks soon enough, with the right speed?
//
// Offline and deterministic: the simulator's sonar model (exact cone geometry,
// 1 % + 5 mm noise, 2 % missed echoes, seeded) pings the kit's four sensors in
// their round robin (0.16 s each, 40 ms apart) from a scripted true vehicle
// motion; every 0.1 s a status report with each sensor's newest reading and
// its age goes into safety::ObstacleLayer exactly as the service feeds it
// (MissionEngine::safety_feed), the pose looked up at the capture time. The
// stop predicates are the engine's: safety::approaching() with the engine's
// hold distance and stop horizon (the "obstacle approaching" protective stop
// while moving) and safety::assess() with the moving tracks.
//
// The motions are the vehicle's real ones: turning on the spot (up to
// 1.5 rad/s), the heading swing of heading_sweep.hpp while driving straight or
// diagonally (100-400 mm/s), and braking from such a drive. Standing objects:
// boxes, pillars and walls of random size and pose 300-2500 mm from the
// outline. Walkers: 0.3-1.6 m/s head-on, crossing the way at 30-90 deg
// (collision course), and across a diagonal drive. The shipped rules were tuned
// on seeds 1-400 (MECANUM_TRACK_SEED0=1); the assertions run on the disjoint
// range from 1001 on. MECANUM_TRACK_BASELINE=1: the tracks without the view
// change; MECANUM_TRACK_ONLY=<seed> MECANUM_TRACK_DEBUG=1: one case, tick by
// tick; MECANUM_TRACK_WHY=1: each standing case's first false stop (with
// MECANUM_TRACK_WHY_ALL=1 every tick's); MECANUM_TRACK_NO_STANDING=1: the
// tracks without the standing-point rule;
// MECANUM_TRACK_IDEAL=1: noiseless sonars.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/angle.hpp"
#include "core/frames.hpp"
#include "core/units.hpp"
#include "safety/obstacle_layer.hpp"
#include "safety/safety_field.hpp"
#include "sim/sonar_model.hpp"
#include "sweep.hpp"

using namespace mecanum;

namespace {

// The engine's defaults (service/engine.hpp): the hold that stops a moving
// vehicle for a track that comes within this much of the outline soon.
constexpr double kApproachHoldDistance = 400.0;
constexpr double kApproachStopHorizon = 1.5;
constexpr double kRadius = 275.0;
constexpr double kTick = 0.05;     // s, the harness' evaluation step
constexpr double kReport = 0.1;    // s between status reports
constexpr double kCycle = 0.16;    // s between two readings of one sensor
constexpr double kPingGap = 0.04;  // s between two sensors' pings

/// A scripted true vehicle motion: translation along `dir` (world) with the
/// speed profile v(t) (constant, braking at `brake_t` with 500 mm/s^2), the
/// heading phi0 + spin * t + swing (amplitude scaled with the speed as in
/// heading_sweep.hpp).
struct Motion {
  Vec2 p0;
  double phi0 = 0;
  Vec2 dir{1, 0};
  double v = 0;
  double brake_t = 1e9;
  double spin = 0;           // rad/s
  double swing = 0;          // rad amplitude
  double period = 3.0;       // s
  double phase = 0;          // rad
  bool swing_scaled = true;  // amplitude * min(1, v(t) / 150)

  [[nodiscard]] double speed(double t) const {
    if (t < brake_t) return v;
    return std::max(0.0, v - 500.0 * (t - brake_t));
  }
  [[nodiscard]] double travelled(double t) const {
    if (t < brake_t) return v * t;
    const double b = std::min(t - brake_t, v / 500.0);
    return v * brake_t + v * b - 250.0 * b * b;
  }
  [[nodiscard]] Pose2 at(double t) const {
    const double scale = swing_scaled && swing > 0 ? std::min(1.0, speed(t) / 150.0) : 1.0;
    const double psi = swing * scale * std::sin(2 * kPi * t / period + phase);
    const Vec2 p = p0 + dir * travelled(t);
    return {p.x, p.y, wrap_angle(phi0 + spin * t + psi)};
  }
  [[nodiscard]] Vec2 velocity(double t) const { return dir * speed(t); }
};

enum class Kind { kStanding, kWalker };

struct Case {
  Kind kind;
  std::string what;
  Motion motion;
  DynamicObstacle obstacle;
  double duration = 5.0;
  Vec2 walker_v;  ///< walkers: the true velocity
  double walker_r = 0;
};

PolygonObstacle rotated_box(Vec2 c, double w, double h, double theta) {
  PolygonObstacle p;
  for (const Vec2 q :
       {Vec2{-w / 2, -h / 2}, Vec2{w / 2, -h / 2}, Vec2{w / 2, h / 2}, Vec2{-w / 2, h / 2}})
    p.points.push_back(c + rotate(q, theta));
  return p;
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// A realistic vehicle motion of one of four kinds.
Motion random_motion(std::mt19937_64& rng, int kind) {
  Motion m;
  m.phi0 = uniform(rng, -kPi, kPi);
  m.phase = uniform(rng, 0, 2 * kPi);
  switch (kind) {
    case 0:  // turn on the spot
      m.spin = uniform(rng, 0.3, 1.5) * (uniform(rng, 0, 1) < 0.5 ? -1 : 1);
      break;
    case 1:  // swing on the spot (the heading's swing at the speed's limit)
      m.swing = uniform(rng, 0.3, 0.52);
      m.period = uniform(rng, 2.2, 4.0);
      m.swing_scaled = false;
      break;
    case 2:  // drive (straight or diagonal) with the swing
    case 3:  // ... and brake
    default: {
      const double offsets[] = {0.0, kPi / 4, -kPi / 4, kPi / 2, -kPi / 2, uniform(rng, -kPi, kPi)};
      m.dir = rotate({1, 0}, m.phi0 + offsets[std::uniform_int_distribution<int>(0, 5)(rng)]);
      m.v = uniform(rng, 100, 400);
      m.swing = 0.5236;
      m.period = 3.0;
      if (kind == 3) m.brake_t = uniform(rng, 0.8, 3.0);
      break;
    }
  }
  return m;
}

Case standing_case(std::uint64_t seed) {
  std::mt19937_64 rng(seed * 7919 + 17);
  Case c{Kind::kStanding, "", random_motion(rng, static_cast<int>(seed % 4)), {}, 5.0, {}, 0};
  const Motion& m = c.motion;
  // Where the object stands: mostly ahead of the travel (where a cone looks
  // while it drives), else anywhere around.
  const double heading = m.v > 0 ? m.dir.angle() : m.phi0;
  const double bearing =
      heading + (uniform(rng, 0, 1) < 0.7 ? uniform(rng, -1.2, 1.2) : uniform(rng, -kPi, kPi));
  const double gap = uniform(rng, 300, 2500);
  const int shape = std::uniform_int_distribution<int>(0, 2)(rng);
  const Vec2 u = rotate({1, 0}, bearing);
  if (shape == 0) {
    const double w = uniform(rng, 200, 1000), h = uniform(rng, 200, 1000);
    const Vec2 centre = m.p0 + u * (kRadius + gap + 0.5 * std::max(w, h));
    c.obstacle.shape = rotated_box(centre, w, h, uniform(rng, 0, kPi));
    c.what = "box";
  } else if (shape == 1) {
    const double r = uniform(rng, 100, 500);
    c.obstacle.shape = CircleObstacle{m.p0 + u * (kRadius + gap + r), r};
    c.what = "pillar";
  } else {
    const double len = uniform(rng, 1500, 4000), th = uniform(rng, 100, 250);
    const Vec2 centre = m.p0 + u * (kRadius + gap + 0.5 * th);
    // A wall facing the vehicle, turned up to 70 deg (oblique faces).
    c.obstacle.shape = rotated_box(centre, th, len, bearing + uniform(rng, -1.2, 1.2));
    c.what = "wall";
  }
  static const char* kMotion[] = {"spin", "swing", "drive", "brake"};
  c.what += '/';
  c.what += kMotion[seed % 4];
  return c;
}

Case walker_case(std::uint64_t seed) {
  std::mt19937_64 rng(seed * 104729 + 3);
  const int layout = static_cast<int>(seed % 4);  // head-on, crossing, diagonal, vehicle turning
  Motion m = random_motion(rng, layout == 3 ? 1 : 2);
  if (layout == 2) m.dir = rotate({1, 0}, m.phi0 + (uniform(rng, 0, 1) < 0.5 ? 1 : -1) * kPi / 4);
  if (layout == 0) m.v = uniform(rng, 100, 250);
  const double speed = uniform(rng, 300, 1600);
  const double r = uniform(rng, 180, 250);
  Case c{Kind::kWalker, "", m, {}, 0, {}, r};
  const Vec2 u = m.v > 0 ? m.dir : rotate({1, 0}, m.phi0 + uniform(rng, -kPi, kPi));
  Vec2 start, w;
  double meet;  // s: when the walker would reach the vehicle (collision course)
  if (layout == 0 || layout == 3) {
    // Head-on (at the vehicle's way or at the standing vehicle), up to 200 mm off.
    const double d = uniform(rng, 1800, 3200);
    const Vec2 n{-u.y, u.x};
    start = m.p0 + u * (kRadius + r + d) + n * uniform(rng, -200, 200);
    w = -u * speed;
    meet = d / (speed + m.v);
    c.what = layout == 0 ? "head-on" : "at-turning";
  } else {
    // Crossing at 30-90 deg on a collision course with the vehicle at time meet.
    const double angle = uniform(rng, kPi / 6, kPi / 2) * (uniform(rng, 0, 1) < 0.5 ? -1 : 1);
    meet = uniform(rng, 2.5, 4.5);
    const Vec2 where = m.p0 + u * (m.v * meet);
    w = rotate(-u, angle) * speed;                               // comes from ahead-beside
    if (uniform(rng, 0, 1) < 0.5) w = rotate(u, angle) * speed;  // or from behind-beside
    start = where - w * meet;
    c.what = layout == 1 ? "crossing" : "diagonal";
  }
  c.walker_v = w;
  const Vec2 end = start + w * (meet + 1.5);
  c.obstacle.shape = CircleObstacle{start, r};
  c.obstacle.path = {{start.x, start.y, 0.0}, {end.x, end.y, meet + 1.5}};
  c.duration = meet + 0.5;
  return c;
}

struct Outcome {
  bool false_stop = false;                // standing: the engine would stop for a moving track
  bool false_mover = false;               // standing: any moving() track at all
  bool false_out_of_view = false;         // standing: a track remembered as a mover out of view
  std::optional<double> last_false_stop;  // standing: s, the latest tick the engine would stop
  // walkers
  bool echoed = false;
  std::optional<double> latency;    // s from the first echo to a correct moving track
  std::optional<double> lead;       // s from the first "approaching" stop to contact
  std::vector<double> speed_error;  // mm/s, |track| - true speed along it
  bool contact = false;             // the walker reaches the outline within the run
};

Outcome run(const Case& c, std::uint64_t seed, bool standing_echoes = true) {
  Scene scene;
  scene.workspace = {-20000, 20000, -20000, 20000};
  scene.vehicle_radius = kRadius;
  scene.dynamic_obstacles = {c.obstacle};
  sim::SonarModel sonars(
      scene, std::getenv("MECANUM_TRACK_IDEAL") ? sim::SonarNoise::ideal() : sim::SonarNoise{},
      seed);
  // The estimate: the true pose with a slowly varying error (the tracker's
  // ~5 mm and 5 mrad), as the pose history would return it.
  const double ex = 3.0 * std::sin(seed * 1.7), ey = 3.0 * std::cos(seed * 2.3);
  auto estimate = [&](double t) {
    const Pose2 p = c.motion.at(t);
    return Pose2{p.x + ex * std::sin(1.3 * t), p.y + ey * std::cos(0.9 * t),
                 p.phi + 0.004 * std::sin(0.7 * t + seed)};
  };
  safety::ObstacleLayerConfig config;
  // MECANUM_TRACK_BASELINE: the rules before the view change (for the table).
  if (std::getenv("MECANUM_TRACK_BASELINE")) config.tracks.view_change = false;
  // MECANUM_TRACK_NO_STANDING: without the standing-point rule.
  if (std::getenv("MECANUM_TRACK_BASELINE") || std::getenv("MECANUM_TRACK_NO_STANDING"))
    config.standing_echoes = false;
  if (!standing_echoes) config.standing_echoes = false;
  safety::ObstacleLayer layer(scene.sonars, config, nullptr);
  const safety::SafetyFieldConfig fields;
  std::vector<safety::SonarReading> newest(scene.sonars.size());
  std::vector<double> taken(scene.sonars.size(), -1.0);
  double next_ping = 0, next_report = 0;
  std::size_t next_sensor = 0;
  Outcome out;
  std::optional<double> first_echo, first_alarm, contact_t;
  for (double t = 0; t <= c.duration + 1e-9; t += kTick) {
    // The pings up to now, in the round robin.
    while (next_ping <= t + 1e-9) {
      const SonarMount& s = scene.sonars[next_sensor];
      const auto r = sonars.ping(s.address, c.motion.at(next_ping), next_ping, {});
      newest[next_sensor] = r ? safety::SonarReading{safety::SonarReading::Kind::kRange, *r, 0}
                              : safety::SonarReading{safety::SonarReading::Kind::kNoEcho, 0, 0};
      taken[next_sensor] = next_ping;
      if (r && !first_echo) first_echo = next_ping;
      next_sensor = (next_sensor + 1) % scene.sonars.size();
      next_ping += next_sensor == 0 ? kCycle - kPingGap * (scene.sonars.size() - 1) : kPingGap;
    }
    if (next_report <= t + 1e-9) {
      std::vector<safety::SonarReading> report = newest;
      for (std::size_t i = 0; i < report.size(); ++i) {
        report[i].age_s = taken[i] < 0 ? 0 : t - taken[i];
        if (taken[i] < 0) report[i].kind = safety::SonarReading::Kind::kNoEcho;
      }
      layer.add_report(t, report, estimate);
      next_report += kReport;
    }
    const Pose2 pose = estimate(t);
    layer.update(t, pose);
    const Pose2 truth = c.motion.at(t);
    const std::vector<safety::Track> moving = layer.tracker().moving();
    if (!layer.tracker().out_of_view_movers().empty()) out.false_out_of_view = true;
    const safety::Track* alarm = safety::approaching(
        moving, pose.position(), t, kRadius + kApproachHoldDistance, kApproachStopHorizon);
    bool field_stop = false;
    if (c.motion.speed(t) >= fields.min_speed) {
      const safety::FieldInput in{pose, c.motion.velocity(t), kRadius, 500.0, 400.0, t};
      const auto a = safety::assess(fields, in, {}, layer.views(), moving);
      field_stop = a.verdict == safety::SafetyAssessment::Verdict::kStop &&
                   a.reason.starts_with("obstacle approaching");
    }
    if (std::getenv("MECANUM_TRACK_DEBUG")) {
      std::printf("t %.2f pose %.0f %.0f %.2f |", t, truth.x, truth.y, truth.phi);
      for (const auto& v : layer.views()) std::printf(" %.0f", v.range.value_or(-1));
      std::printf(" |");
      for (const auto& k : layer.tracker().tracks())
        std::printf(" [s%d n%d p %.0f,%.0f v %.0f,%.0f sw %.0f]", k.sensor, k.updates, k.p.x, k.p.y,
                    k.v.x, k.v.y, k.sweep);
      std::printf("%s\n", alarm ? " ALARM" : "");
    }
    if (c.kind == Kind::kStanding) {
      // Truncated where the drive would reach the object (the points' field
      // stops it there): what matters is the false alarms before.
      if (obstacle_distance(c.obstacle.shape, truth.position()) < kRadius + 100) break;
      out.false_mover |= !moving.empty();
      if (alarm && (!out.false_stop || std::getenv("MECANUM_TRACK_WHY_ALL")) &&
          std::getenv("MECANUM_TRACK_WHY"))
        std::printf("WHY %s t %.2f since_echo %.2f updates %d speed %.0f dist %.0f sweep %.0f\n",
                    c.what.c_str(), t, t - alarm->t, alarm->updates, alarm->v.norm(),
                    (alarm->p - pose.position()).norm(), alarm->sweep);
      out.false_stop |= alarm != nullptr || field_stop;
      if (alarm != nullptr || field_stop) out.last_false_stop = t;
      continue;
    }
    const auto shape = c.obstacle.at(t);
    const Vec2 centre = std::get<CircleObstacle>(*shape).centre;
    const double gap = (centre - truth.position()).norm() - kRadius - c.walker_r;
    if (gap <= 0 && !contact_t) contact_t = t;
    auto is_walker = [&](const safety::Track& k) {
      return (k.at(t) - centre).norm() < c.walker_r + 350 && k.v.dot(c.walker_v) > 0;
    };
    if (alarm && !first_alarm && is_walker(*alarm)) first_alarm = t;
    if (field_stop && !first_alarm) first_alarm = t;
    for (const safety::Track& k : moving) {
      if (!is_walker(k)) continue;
      if (!out.latency && first_echo) out.latency = t - *first_echo;
      const Vec2 along = k.v / k.v.norm();
      out.speed_error.push_back(k.v.norm() - c.walker_v.dot(along));
      break;
    }
    if (contact_t) break;
  }
  out.echoed = first_echo.has_value();
  out.contact = contact_t.has_value();
  if (first_alarm && contact_t) out.lead = *contact_t - *first_alarm;
  return out;
}

/// Appends " seed:what" to a list of cases to look at.
void note(std::string& list, std::uint64_t seed, const std::string& what) {
  list += ' ';
  list += std::to_string(seed);
  list += ':';
  list += what;
}

std::uint64_t seed0() {
  const char* only = std::getenv("MECANUM_TRACK_ONLY");
  if (only) return std::strtoull(only, nullptr, 10);
  const char* s = std::getenv("MECANUM_TRACK_SEED0");
  return s ? std::strtoull(s, nullptr, 10) : 1001;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

TEST(TrackClassification, StandingObjectsSeenByTurningAndDrivingConesAreNotApproaching) {
  const char* only = std::getenv("MECANUM_TRACK_ONLY");
  const int n = only ? 1 : mecanum::testing::sweep(400);
  int stops = 0, movers = 0, out_of_view = 0;
  std::vector<std::pair<std::string, int>> by_kind;  // what -> false stops
  std::vector<std::pair<std::string, int>> totals;
  auto bump = [](std::vector<std::pair<std::string, int>>& v, const std::string& k, int d) {
    for (auto& [name, count] : v)
      if (name == k) {
        count += d;
        return;
      }
    v.emplace_back(k, d);
  };
  std::string failing;
  for (int i = 0; i < n; ++i) {
    const std::uint64_t seed = seed0() + static_cast<std::uint64_t>(i);
    const Case c = standing_case(seed);
    const Outcome o = run(c, seed);
    stops += o.false_stop;
    movers += o.false_mover;
    out_of_view += o.false_out_of_view;
    bump(totals, c.what, 1);
    bump(by_kind, c.what, o.false_stop);
    if (o.false_stop && failing.size() < 4000) note(failing, seed, c.what);
  }
  std::printf(
      "standing cases (seeds %llu..%llu): false stops %d/%d (%.1f %%), any mover %d/%d, "
      "remembered as a mover out of view %d/%d\n",
      static_cast<unsigned long long>(seed0()), static_cast<unsigned long long>(seed0() + n - 1),
      stops, n, 100.0 * stops / n, movers, n, out_of_view, n);
  for (std::size_t k = 0; k < totals.size(); ++k)
    std::printf("  %-14s false stops %3d / %3d\n", totals[k].first.c_str(), by_kind[k].second,
                totals[k].second);
  std::printf("  false stops at:%s\n", failing.c_str());
  // Measured on seeds 1001-1400: 140 (35.0 %); before the standing-point
  // rule 180 (45.0 %), before the view change 191 (47.8 %); on seeds
  // 5001-5400 (never tuned on) 130 (32.5 %, 155 before). The statistics are the release
  // build's (sweep.hpp).
  if (!mecanum::testing::kSanitized) {
    EXPECT_LE(stops, n * 38 / 100);
  }
}

TEST(TrackClassification, WalkersBecomeMovingTracksSoonAndStopTheVehicleInTime) {
  const char* only = std::getenv("MECANUM_TRACK_ONLY");
  const int n = only ? 1 : mecanum::testing::sweep(400);
  int echoed = 0, detected = 0, detected_1s = 0, contacts = 0, in_time = 0;
  std::vector<double> latencies, errors;
  struct Row {
    std::string what;
    int n = 0, echoed = 0, det = 0, contacts = 0, in_time = 0;
  };
  std::vector<Row> rows;
  std::string late;
  for (int i = 0; i < n; ++i) {
    const std::uint64_t seed = seed0() + static_cast<std::uint64_t>(i);
    const Case c = walker_case(seed);
    const Outcome o = run(c, seed);
    Row* row = nullptr;
    for (Row& r : rows)
      if (r.what == c.what) row = &r;
    if (!row) row = &rows.emplace_back(Row{c.what});
    ++row->n;
    if (!o.echoed) continue;
    ++echoed, ++row->echoed;
    if (o.latency) {
      ++detected, ++row->det;
      latencies.push_back(*o.latency);
      if (*o.latency <= 1.0) ++detected_1s;
    }
    if (!o.speed_error.empty()) errors.push_back(std::abs(median(o.speed_error)));
    if (o.contact) {
      ++contacts, ++row->contacts;
      // The stop must come at least the time to rest (0.78 s at 200 mm/s)
      // before the walker reaches the outline.
      const bool ok = o.lead && *o.lead >= 0.8;
      in_time += ok, row->in_time += ok;
      if (!ok && late.size() < 4000) note(late, seed, c.what);
    }
  }
  std::printf(
      "walkers (seeds %llu..%llu): echoed %d/%d, moving track %d (within 1 s of the first echo "
      "%d), latency median %.2f s, |speed error| median %.0f mm/s; collision course %d: stop >= "
      "0.8 s before contact %d (%.1f %%)\n",
      static_cast<unsigned long long>(seed0()), static_cast<unsigned long long>(seed0() + n - 1),
      echoed, n, detected, detected_1s, median(latencies), median(errors), contacts, in_time,
      contacts ? 100.0 * in_time / contacts : 0.0);
  for (const Row& r : rows)
    std::printf("  %-11s n %3d echoed %3d moving %3d contact %3d stopped in time %3d\n",
                r.what.c_str(), r.n, r.echoed, r.det, r.contacts, r.in_time);
  std::printf("  late at:%s\n", late.c_str());
  // Measured on seeds 1001-1400 (the same before the view change): 286 of 394
  // within 1 s, 263 of 394 in time, speed error 82 mm/s.
  if (!mecanum::testing::kSanitized) {
    EXPECT_GE(detected_1s, echoed * 70 / 100);
    EXPECT_GE(in_time, contacts * 64 / 100);
    EXPECT_LE(median(errors), 150.0);
  }
}

TEST(TrackClassification, AnObliqueFaceSweptAgainByTheSwingingConeIsNotApproaching) {
  // The vehicle swings its heading on the spot (30 deg, 3 s: the swing of
  // heading_sweep.hpp at full speed) in front of a wall 0.9-1.5 m away turned
  // 35-60 deg: the front cone's edge slides along the oblique face, its range
  // falls at up to ~600 mm/s while the cone turns towards the face's near
  // end. The first sweep over it is ambiguous (a walker coming in the cone
  // looks the same, docs/safety.md); every later sweep finds the face's own
  // older echoes where the cone's edge meets it (Echo::on_standing) and is no
  // approach. Without that rule the later sweeps stop the vehicle.
  const int n = mecanum::testing::sweep(24);
  int late_stops = 0, late_stops_without = 0;
  for (int i = 0; i < n; ++i) {
    const std::uint64_t seed = 7001 + static_cast<std::uint64_t>(i);
    std::mt19937_64 rng(seed);
    Case c{Kind::kStanding, "wall", {}, {}, 9.0, {}, 0};
    c.motion.phi0 = uniform(rng, -kPi, kPi);
    c.motion.swing = 0.5236;
    c.motion.period = 3.0;
    c.motion.swing_scaled = false;
    c.motion.phase = uniform(rng, 0, 2 * kPi);
    const Vec2 u = rotate({1, 0}, c.motion.phi0);
    const double gap = uniform(rng, 900, 1500), turn = uniform(rng, 0.6, 1.05);
    c.obstacle.shape = rotated_box(c.motion.p0 + u * (kRadius + gap + 75), 150, 3000,
                                   c.motion.phi0 + (i % 2 ? turn : -turn));
    auto late = [](const Outcome& o) { return o.last_false_stop && *o.last_false_stop > 3.5; };
    late_stops += late(run(c, seed));
    late_stops_without += late(run(c, seed, false));
  }
  std::printf(
      "oblique faces swept again: a stop after the first period in %d of %d (without the "
      "standing-point rule %d)\n",
      late_stops, n, late_stops_without);
  // Measured (24 cases): 14 with the rule, 24 without. The rest are first
  // sweeps over parts of the face no earlier cone edge met, jumps the cone's
  // move does not explain, and the one echo a started-afresh track still
  // needs (the rule keeps these for a trolley that stood and starts moving:
  // side-diagonal).
  if (!mecanum::testing::kSanitized) {
    EXPECT_GE(late_stops_without, n * 3 / 4);  // the case is the one the rule is for
    EXPECT_LE(late_stops, n * 2 / 3);
  }
}
