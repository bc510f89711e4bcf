// Online trajectories: planning from a moving state, pause (stop_at) and
// resume (resume_along), per-segment speed caps. Seeded property tests; the
// oracles are finite differences, closed-form braking and plans from rest.
#include <gtest/gtest.h>

#include "sweep.hpp"

#include <cmath>
#include <map>
#include <random>
#include <string>

#include "core/angle.hpp"
#include "trajectory/trajectory.hpp"

using namespace mecanum;

namespace {

/// Time and distance of the fastest stop from speed w (acceleration 0) under
/// (a, j), written out independently of the library: trapezoid w / a; with
/// jerk the S-curve ramp (plateau when w >= a^2 / j), mean speed w / 2.
double brake_time(double w, double a, double j) {
  w = std::abs(w);
  if (j <= 0) return w / a;
  return w >= a * a / j ? w / a + a / j : 2 * std::sqrt(w / j);
}

/// Time-optimal 1-D motion (trapezoidal limits V, A) from speed v0 to rest at
/// displacement d, by its own closed form: mirrored so that the target is not
/// behind the stopping point, accelerate toward it to vp (or V, cruise), brake.
double optimal_1d(double d, double v0, double V, double A) {
  if (d < v0 * std::abs(v0) / (2 * A)) d = -d, v0 = -v0;
  const double vp = std::sqrt(A * d + v0 * v0 / 2);
  if (vp <= V) return (2 * vp - v0) / A;
  return (V - v0) / A + V / A + (d - (V * V - v0 * v0) / (2 * A) - V * V / (2 * A)) / V;
}

/// Lower bound on any plan's duration from the heading alone (trapezoidal):
/// the best 1-D optimum over the equivalent goal headings.
double heading_lower_bound(const TrajectoryRequest& r) {
  const double d = angle_diff(r.to.phi, r.from.phi);
  double best = 1e300;
  for (int k = -4; k <= 4; ++k)
    best = std::min(
        best, optimal_1d(d + k * kTwoPi, r.initial_velocity.omega, r.limits.omega, r.limits.alpha));
  return best;
}

struct Violations {
  double speed = 0, acc = 0, omega = 0, alpha = 0, jerk = 0, jerk_rot = 0;
  double dpos = 0, dvel = 0, fd_vel = 0;  // continuity / consistency excesses
  double t_worst_jerk = 0, t_worst_dvel = 0;
};

/// Dense scan: limits (as ratios to the limit), continuity of position and
/// velocity by finite differences, velocity = d position / dt (central
/// differences, an oracle independent of how velocity is computed).
Violations scan(const Trajectory& tr, const Limits& lim, double v_allow, double w_allow, int n,
                double t_skip = 0) {
  Violations m;
  const double T = tr.duration(), dt = T / n;
  if (T <= 0) return m;
  const AxisLimits rot = lim.rotation();
  TrajectoryState prev = tr.at(0);
  for (int k = 1; k <= n; ++k) {
    const double t = k * dt;
    const TrajectoryState s = tr.at(t);
    m.speed = std::max(m.speed, s.velocity.linear().norm() / v_allow);
    m.acc = std::max(m.acc, s.acceleration.linear().norm() / lim.a);
    m.omega = std::max(m.omega, std::abs(s.velocity.omega) / w_allow);
    m.alpha = std::max(m.alpha, std::abs(s.acceleration.omega) / lim.alpha);
    if (lim.jerk > 0 && t > t_skip + dt) {
      const double jr =
          (s.acceleration.linear() - prev.acceleration.linear()).norm() / (lim.jerk * dt);
      if (jr > m.jerk) m.jerk = jr, m.t_worst_jerk = t;
      m.jerk_rot = std::max(
          m.jerk_rot, std::abs(s.acceleration.omega - prev.acceleration.omega) / (rot.j * dt));
    }
    m.dpos = std::max(m.dpos, (s.pose.position() - prev.pose.position()).norm() -
                                  v_allow * dt * (1 + 1e-6) - 1e-9);
    const double dv =
        (s.velocity.linear() - prev.velocity.linear()).norm() - lim.a * dt * (1 + 1e-6) - 1e-9;
    if (dv > m.dvel) m.dvel = dv, m.t_worst_dvel = t;
    if (k < n) {
      // Central difference of the position vs the reported velocity: the
      // error of a central difference is <= (max |acc| jump) dt / 2 + O(dt^2).
      const Vec2 fd = (tr.at(t + dt).pose.position() - tr.at(t - dt).pose.position()) / (2 * dt);
      m.fd_vel = std::max(m.fd_vel, (fd - s.velocity.linear()).norm() - lim.a * dt - 1e-6);
    }
    prev = s;
  }
  return m;
}

void expect_within(const Violations& m, const Limits& lim, const std::string& what) {
  constexpr double kTol = 1 + 1e-9;  // rounding only: every bound is exact in the construction
  EXPECT_LE(m.speed, kTol) << what;
  EXPECT_LE(m.acc, kTol) << what << " (incl. centripetal)";
  EXPECT_LE(m.omega, kTol) << what;
  EXPECT_LE(m.alpha, kTol) << what;
  if (lim.jerk > 0) {
    // Finite differences of the acceleration over one sample: <= j dt, up to
    // the rounding of differences of nearly equal numbers.
    EXPECT_LE(m.jerk, 1 + 1e-6) << what << " at t = " << m.t_worst_jerk;
    EXPECT_LE(m.jerk_rot, 1 + 1e-6) << what;
  }
  EXPECT_LE(m.dpos, 0.0) << what << " position jumps";
  EXPECT_LE(m.dvel, 0.0) << what << " velocity jumps at t = " << m.t_worst_dvel;
  EXPECT_LE(m.fd_vel, 0.0) << what << " velocity is not d position / dt";
}

struct Case {
  TrajectoryRequest req;
  const char* kind;
};

/// Random moving states in every category the service meets.
Case random_case(std::mt19937_64& rng, int i, bool jerk) {
  std::uniform_real_distribution<double> pos(-2000, 2000), ang(-4, 4), u(0, 1);
  Case c;
  TrajectoryRequest& r = c.req;
  if (i % 4 == 1)
    r.limits = {50 + 400 * u(rng), 50 + 400 * u(rng), 0.5 + 4 * u(rng), 0.5 + 4 * u(rng)};
  if (jerk) r.limits.jerk = i % 4 == 1 ? 100 + 3000 * u(rng) : Limits::kDefaultJerk;
  r.from = {pos(rng), pos(rng), ang(rng)};
  r.to = {pos(rng), pos(rng), ang(rng)};
  const double dir = ang(rng);
  const double speed = (i % 10 == 0 ? 1.0 : u(rng)) * r.limits.v;
  r.initial_velocity = {speed * std::cos(dir), speed * std::sin(dir),
                        (2 * u(rng) - 1) * r.limits.omega};
  const Vec2 fwd{std::cos(dir), std::sin(dir)}, left{-fwd.y, fwd.x};
  c.kind = "random";
  switch (i % 9) {
    case 2:  // hairpin: the goal behind the direction of travel
      c.kind = "hairpin";
      r.to = {r.from.x - fwd.x * 800 * u(rng) + left.x * 200 * (u(rng) - 0.5),
              r.from.y - fwd.y * 800 * u(rng) + left.y * 200 * (u(rng) - 0.5), ang(rng)};
      break;
    case 4:  // zero displacement while moving (and turning to a new heading)
      c.kind = "zero-displacement";
      r.to = {r.from.x, r.from.y, ang(rng)};
      break;
    case 5:  // tiny distance
      c.kind = "tiny";
      r.to = {r.from.x + 3 * (u(rng) - 0.5), r.from.y + 3 * (u(rng) - 0.5), ang(rng)};
      break;
    case 6:  // turning on the spot while the translation starts at rest
      c.kind = "rotating-only";
      r.initial_velocity.vx = r.initial_velocity.vy = 0;
      break;
    case 7:  // straight ahead
      c.kind = "ahead";
      r.to = {r.from.x + fwd.x * 1500 * u(rng), r.from.y + fwd.y * 1500 * u(rng), ang(rng)};
      break;
    default:
      break;
  }
  if (i % 3 == 0) {
    for (int k = 0; k < 1 + i % 4; ++k) r.via.push_back({pos(rng), pos(rng)});
    r.blend_radius = 30 + 300 * u(rng);
  }
  if (jerk && i % 2 == 0) {
    // Tangential acceleration (matched) plus a normal part (not representable).
    const double at = (2 * u(rng) - 1) * r.limits.a, an = (2 * u(rng) - 1) * r.limits.a;
    r.initial_acceleration = {fwd.x * at + left.x * an, fwd.y * at + left.y * an,
                              (2 * u(rng) - 1) * r.limits.alpha};
  }
  return c;
}

/// Time-optimal rest-to-rest motion over |d| under (V, A, J) by its own
/// closed form (J = 0: trapezoid): cruise when the distance allows V,
/// else the peak speed from d = vp (vp / A + A / J) with a plateau of A,
/// else from d = 2 vp sqrt(vp / J) (triangular acceleration).
double rest_to_rest_time(double d, double V, double A, double J) {
  d = std::abs(d);
  if (d == 0) return 0;
  if (J <= 0) {
    const double vp = std::min(V, std::sqrt(A * d));
    return vp / A + d / vp;
  }
  auto ramp = [&](double v) { return v >= A * A / J ? v / A + A / J : 2 * std::sqrt(v / J); };
  if (d >= V * ramp(V)) return ramp(V) + d / V;  // a ramp's mean speed is v / 2
  double vp = 0.5 * A * (-A / J + std::sqrt(A * A / (J * J) + 4 * d / A));
  if (vp < A * A / J) vp = std::cbrt(d * d * J / 4);
  return 2 * ramp(vp);
}

/// The baseline the online plan must beat: brake to rest along the current
/// direction (and stop turning) at the limits, then plan from rest. Point to
/// point entirely by the closed forms above (independent of the planner);
/// through via points the plan from rest is plan_trajectory's (the
/// from-rest path, not the online candidates).
double brake_then_plan(const TrajectoryRequest& r) {
  const double w = r.initial_velocity.linear().norm(), om = r.initial_velocity.omega;
  const AxisLimits rot = r.limits.rotation();
  const double tb = brake_time(w, r.limits.a, r.limits.jerk);
  const double tr = brake_time(om, rot.a, rot.j);
  TrajectoryRequest rest = r;
  rest.initial_velocity = {};
  rest.initial_acceleration = {};
  const Vec2 u = w > 0 ? r.initial_velocity.linear() / w : Vec2{};
  rest.from.x += u.x * w * tb / 2;  // a symmetric ramp's mean speed is w / 2
  rest.from.y += u.y * w * tb / 2;
  rest.from.phi += om * tr / 2;
  if (r.via.empty() && r.segment_speed.empty()) {
    // Both parts from rest arrive together: the slower one's optimum.
    const double dist = (rest.to.position() - rest.from.position()).norm();
    const double turn = angle_diff(rest.to.phi, rest.from.phi);
    return std::max(tb, tr) +
           std::max(rest_to_rest_time(dist, r.limits.v, r.limits.a, r.limits.jerk),
                    rest_to_rest_time(turn, rot.v, rot.a, rot.j));
  }
  auto p = plan_trajectory(rest);
  EXPECT_TRUE(p) << p.error();
  return std::max(tb, tr) + (p ? p->duration() : 0.0);
}

void check_online(bool jerk, int n_cases, std::uint64_t seed, double min_faster) {
  std::mt19937_64 rng(seed);
  int faster = 0, compared = 0, ties_1d = 0;
  std::map<std::string, std::pair<int, int>> per_kind;  // faster, compared
  double worst_ratio = 0;
  for (int i = 0; i < n_cases; ++i) {
    const Case c = random_case(rng, i, jerk);
    const TrajectoryRequest& r = c.req;
    const std::string what = std::string(c.kind) + " case " + std::to_string(i);
    auto tr = plan_trajectory(r);
    ASSERT_TRUE(tr) << what << ": " << tr.error();
    const TrajectoryState s0 = tr->at(0);
    ASSERT_EQ(s0.pose, r.from) << what;
    ASSERT_EQ(s0.velocity, r.initial_velocity) << what;
    // ... and the motion really starts with it (no jump right after t = 0).
    const TrajectoryState s1 = tr->at(1e-9);
    ASSERT_LE((s1.velocity.linear() - r.initial_velocity.linear()).norm(), 1e-6) << what;
    ASSERT_NEAR(s1.velocity.omega, r.initial_velocity.omega, 1e-6) << what;
    const double w = r.initial_velocity.linear().norm();
    if (jerk && w > 0) {
      // Matched: the tangential acceleration (clipped to what the limits can
      // absorb, so at most the given one in magnitude).
      const Vec2 u = r.initial_velocity.linear() / w;
      const double at = s1.acceleration.linear().dot(u),
                   given = r.initial_acceleration.linear().dot(u);
      ASSERT_LE(std::abs(at), std::abs(given) + 2e-9 * r.limits.jerk) << what;
      ASSERT_GE(at * given, -std::abs(given) * 2e-9 * r.limits.jerk) << what;
    }
    const Violations m = scan(*tr, r.limits, r.limits.v, r.limits.omega, 3000, jerk ? 1e-9 : 0);
    expect_within(m, r.limits, what);
    if (::testing::Test::HasFailure()) return;
    const TrajectoryState end = tr->at(tr->duration());
    ASSERT_EQ(end.pose.x, r.to.x) << what;
    ASSERT_EQ(end.pose.y, r.to.y) << what;
    ASSERT_NEAR(angle_diff(end.pose.phi, r.to.phi), 0.0, 1e-9) << what;
    ASSERT_EQ(end.velocity, Twist2{}) << what;
    if (jerk) {
      ASSERT_EQ(end.acceleration, Twist2{}) << what;
    }
    ASSERT_NEAR(end.path_position, tr->path().length(), 1e-9) << what;
    // Geometry: the path leaves along the direction of travel.
    if (w > 0) {
      const auto& e0 = tr->path().elements().front();
      ASSERT_LE((e0.tangent_at(0) - r.initial_velocity.linear() / w).norm(), 1e-9) << what;
      ASSERT_GE(tr->lead_in_length(), 0.0);
    }
    // Faster than braking first (jerk comparisons without a given acceleration,
    // where the braking baseline is the plain S-curve).
    if (!jerk || r.initial_acceleration == Twist2{}) {
      const double base = brake_then_plan(r);
      EXPECT_LE(tr->duration(), base * (1 + 1e-9) + 1e-12)
          << what << " slower than braking first: trans " << tr->translation_optimum() << " rot "
          << tr->rotation_optimum() << " v0 " << r.initial_velocity.vx << ","
          << r.initial_velocity.vy << "," << r.initial_velocity.omega << " lim " << r.limits.v
          << " " << r.limits.a << " " << r.limits.omega << " " << r.limits.alpha << " dphi "
          << angle_diff(r.to.phi, r.from.phi);
      const bool heading_optimal = !jerk && base <= heading_lower_bound(r) * (1 + 1e-9);
      if (std::string(c.kind) == "zero-displacement" || std::string(c.kind) == "rotating-only" ||
          heading_optimal) {
        // The braking baseline is already optimal: straight back (the 1-D
        // optimum), nothing to translate, or the heading alone needs that long.
        ++ties_1d;
      } else {
        ++compared;
        auto& pk = per_kind[c.kind];
        ++pk.second;
        if (tr->duration() < base * (1 - 1e-9)) {
          ++faster, ++pk.first;
        } else if (getenv("ONLINE_DEBUG")) {
          std::printf("tie %s: T %.9g base %.9g trans %g rot %g lead %g\n", what.c_str(),
                      tr->duration(), base, tr->translation_optimum(), tr->rotation_optimum(),
                      tr->lead_in_length());
          std::printf("  from %.17g,%.17g to %.17g,%.17g v0 %.17g,%.17g lim %.17g %.17g via %zu\n",
                      r.from.x, r.from.y, r.to.x, r.to.y, r.initial_velocity.vx,
                      r.initial_velocity.vy, r.limits.v, r.limits.a, r.via.size());
        }
        worst_ratio = std::max(worst_ratio, tr->duration() / base);
      }
    }
  }
  const double fraction = static_cast<double>(faster) / compared;
  std::printf(
      "  %s: faster than brake-then-plan in %d of %d cases (%.2f %%), worst ratio %.4f; "
      "%d cases where braking first is optimal not counted\n",
      jerk ? "jerk" : "trapezoid", faster, compared, 100 * fraction, worst_ratio, ties_1d);
  for (const auto& [kind, n] : per_kind)
    std::printf("    %-18s faster in %4d of %4d\n", kind.c_str(), n.first, n.second);
  ::testing::Test::RecordProperty("faster_fraction", std::to_string(fraction));
  EXPECT_GE(fraction, min_faster);
}

}  // namespace

TEST(Online, ZeroInitialStateIsTodaysPlan) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> pos(-2000, 2000), ang(-4, 4);
  for (int i = 0; i < 300; ++i) {
    TrajectoryRequest r{{pos(rng), pos(rng), ang(rng)}, {}, {pos(rng), pos(rng), ang(rng)}, {}};
    if (i % 2) r.via = {{pos(rng), pos(rng)}};
    if (i % 3 == 0) r.limits.jerk = Limits::kDefaultJerk;
    auto a = plan_trajectory(r);
    ASSERT_TRUE(a);
    EXPECT_EQ(a->lead_in_length(), 0.0);
    EXPECT_EQ(a->at(0).velocity, Twist2{});
  }
}

TEST(Online, TrapezoidalFromRandomMovingStates) {
  check_online(false, mecanum::testing::sweep(3000), 2024,
               mecanum::testing::kSanitized ? 0.9 : 0.99);
}

// With jerk limits 1 of 1168 still ties with braking first (99.91 % faster
// measured; 99.74-100 % over seeds 1-8): a goal behind a first via point, the
// gain of the curved braking found there below the 1e-9 tie tolerance.
TEST(Online, JerkLimitedFromRandomMovingStates) {
  check_online(true, mecanum::testing::sweep(3000), 2025,
               mecanum::testing::kSanitized ? 0.75 : 0.995);
}

// Whether an element of the trajectory's lead-in (the part before the
// straight run to the goal) satisfies pred.
template <class Pred>
bool lead_in_has(const Trajectory& tr, Pred pred) {
  for (const auto& e : tr.path().elements())
    if (e.s0 < tr.lead_in_length() && pred(e)) return true;
  return false;
}

TEST(Online, HairpinBrakesOnACurveTowardTheGoal) {
  // 200 mm/s along +x, goal 600 mm behind and 400 mm to the left: braking on a
  // curve that bends left lands the stop nearer the goal than braking straight.
  TrajectoryRequest r{{0, 0, 0}, {}, {-600, 400, 0}, {}};
  r.initial_velocity = {200, 0, 0};
  auto tr = plan_trajectory(r);
  ASSERT_TRUE(tr);
  const double base = brake_then_plan(r);
  EXPECT_LT(tr->duration(), base * (1 - 1e-6));
  // The lead-in (up to the stop) contains a curve.
  EXPECT_TRUE(
      lead_in_has(*tr, [](const PathElement& e) { return e.kind != PathElement::Kind::kLine; }));
  EXPECT_GT(tr->at(tr->duration() / 4).pose.y, 0.0) << "bends toward the goal's side";
  std::printf("  hairpin (trapezoid): %.5f s, braking straight first %.5f s\n", tr->duration(),
              base);
}

TEST(Online, JerkLimitedHairpinReversesThroughZeroSpeed) {
  // The same hairpin with jerk limits: braking to rest ramps the acceleration
  // to zero and back up; reversing through zero speed keeps it at the limit.
  // The velocity passes zero once, with |acceleration| = a there, and comes
  // back along the line of travel.
  TrajectoryRequest r{{0, 0, 0}, {}, {-600, 400, 0}, {}};
  r.limits.jerk = Limits::kDefaultJerk;
  r.initial_velocity = {200, 0, 0};
  auto tr = plan_trajectory(r);
  ASSERT_TRUE(tr);
  const double base = brake_then_plan(r);
  // (Braking on a curve gained 0.4 ms here; the reversal gains 48 ms, the
  // turn at low speed after it costing part of the 2 a / j saved.)
  EXPECT_LT(tr->duration(), base - 0.03);
  // Find where the velocity along +x changes sign (sampled, then bisected).
  double lo = 0, hi = 0;
  for (int k = 1; k <= 2000; ++k) {
    const double t = tr->duration() * k / 2000;
    if (tr->at(t).velocity.vx < 0) {
      hi = t, lo = tr->duration() * (k - 1) / 2000;
      break;
    }
  }
  ASSERT_GT(hi, 0.0);
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (tr->at(mid).velocity.vx >= 0 ? lo : hi) = mid;
  }
  const TrajectoryState z = tr->at(hi);
  EXPECT_LE(z.velocity.linear().norm(), 1e-6);
  EXPECT_NEAR(z.acceleration.vx, -r.limits.a, 1e-6) << "full deceleration through zero speed";
  EXPECT_NEAR(z.pose.y, 0.0, 1e-9) << "on the line of travel";
  std::printf("  hairpin (jerk %g): %.5f s, braking straight first %.5f s\n", r.limits.jerk,
              tr->duration(), base);
}

TEST(Online, JerkLimitedSlowStartBendsItsBrakingTowardTheGoal) {
  // 11 mm/s along +x, the goal 3 m to the left: too slow for a plateau of
  // constant deceleration (|v0| < a^2 / j) and a turn at that speed is slower
  // than stopping. Braking on a clothoid at a slightly lower tangential jerk
  // (the jerk vector's normal part takes the rest) lands the stop nearer the
  // goal; the gain is small (second order in the bend) but strict.
  TrajectoryRequest r{{0, 0, 0}, {}, {400, 3100, 0}, {}};
  r.limits.jerk = Limits::kDefaultJerk;
  r.initial_velocity = {11, 0, 0};
  auto tr = plan_trajectory(r);
  ASSERT_TRUE(tr);
  const double base = brake_then_plan(r);
  EXPECT_LT(tr->duration(), base * (1 - 1e-8));
  // The lead-in (up to the stop) is a clothoid.
  EXPECT_TRUE(lead_in_has(
      *tr, [](const PathElement& e) { return e.kind == PathElement::Kind::kClothoid; }));
  expect_within(scan(*tr, r.limits, r.limits.v, r.limits.omega, 20000, 1e-9), r.limits,
                "slow start");
  std::printf("  slow start (jerk %g): %.9f s, braking straight first %.9f s\n", r.limits.jerk,
              tr->duration(), base);
}

TEST(Online, JerkStaysBoundedWhereTheVehicleStartsAgainAfterACusp) {
  // Seed 4, case 2414 of the sweep (a hairpin with a given deceleration):
  // the braking's stop and the next line's start rounded 1e-14 mm apart,
  // and the first microseconds after the cusp were put on the braking line,
  // the acceleration pointing back along it (finite-difference jerk 1.0033 j).
  std::mt19937_64 rng(4);
  Case c;
  for (int i = 0; i <= 2414; ++i) c = random_case(rng, i, true);
  auto tr = plan_trajectory(c.req);
  ASSERT_TRUE(tr);
  expect_within(scan(*tr, c.req.limits, c.req.limits.v, c.req.limits.omega, 3000, 1e-9),
                c.req.limits, "after the cusp");
}

TEST(Online, RejectsBadInitialStates) {
  TrajectoryRequest r{{0, 0, 0}, {}, {1000, 0, 0}, {}};
  r.initial_velocity = {NAN, 0, 0};
  EXPECT_FALSE(plan_trajectory(r));
  r.initial_velocity = {r.limits.v * 1.02, 0, 0};
  auto far = plan_trajectory(r);
  ASSERT_FALSE(far);
  EXPECT_NE(far.error().find("initial speed"), std::string::npos) << far.error();
  r.initial_velocity = {0, 0, r.limits.omega * 1.5};
  EXPECT_FALSE(plan_trajectory(r));
  r.initial_velocity = {};
  r.initial_acceleration = {0, INFINITY, 0};
  EXPECT_FALSE(plan_trajectory(r));
}

TEST(Online, SlightlyAboveTheLimitsIsBrakedDown) {
  for (double jerk : {0.0, 600.0}) {
    TrajectoryRequest r{{0, 0, 0}, {}, {1500, 300, 1}, {}};
    r.limits.jerk = jerk;
    r.initial_velocity = {r.limits.v * 1.005, 0, r.limits.omega * 1.005};
    auto tr = plan_trajectory(r);
    ASSERT_TRUE(tr) << tr.error();
    EXPECT_EQ(tr->at(0).velocity, r.initial_velocity);
    // The speed never rises above the start and is within the limit after braking.
    const Violations m = scan(*tr, r.limits, r.limits.v * 1.005, r.limits.omega * 1.005, 3000);
    expect_within(m, r.limits, "over limit");
    const double t_brake = brake_time(0.005 * r.limits.v, r.limits.a, jerk) + 1e-9;
    for (int k = 0; k <= 1000; ++k) {
      const double t = t_brake + (tr->duration() - t_brake) * k / 1000.0;
      ASSERT_LE(tr->at(t).velocity.linear().norm(), r.limits.v * (1 + 1e-9)) << t;
    }
    EXPECT_EQ(tr->at(tr->duration()).pose.x, 1500);
  }
}

namespace {

/// Distance from `p` to the original trajectory's geometry at the same arc
/// length: the original passes arc length s at some time (found by bisection
/// on its monotone path_position), compare the positions there.
double distance_to_original(const Trajectory& orig, Vec2 p, double s) {
  double lo = 0, hi = orig.duration();
  for (int it = 0; it < 200 && hi - lo > 1e-15 * (1 + hi); ++it) {
    const double mid = 0.5 * (lo + hi);
    (orig.at(mid).path_position < s ? lo : hi) = mid;
  }
  return std::min((orig.at(lo).pose.position() - p).norm(),
                  (orig.at(hi).pose.position() - p).norm());
}

}  // namespace

TEST(Online, PauseStaysOnThePathAndResumeReachesTheGoal) {
  for (bool jerk : {false, true}) {
    std::mt19937_64 rng(jerk ? 31 : 30);
    std::uniform_real_distribution<double> u(0, 1);
    double worst_off_path = 0, worst_stop_ratio = 0;
    int on_line = 0;
    for (int i = 0; i < mecanum::testing::sweep(400); ++i) {
      Case c = random_case(rng, i, jerk);
      if (i % 5 == 0) c.req.initial_velocity = {};  // pause plans that started at rest too
      const TrajectoryRequest& r = c.req;
      const std::string what = std::string(c.kind) + " case " + std::to_string(i);
      auto tr = plan_trajectory(r);
      ASSERT_TRUE(tr) << what << tr.error();
      const double t = tr->duration() * u(rng);
      const Trajectory stop = tr->stop_at(t);
      const TrajectoryState o = tr->at(t), s0 = stop.at(0);
      ASSERT_EQ(s0.pose, o.pose) << what;
      ASSERT_EQ(s0.velocity, o.velocity) << what;
      ASSERT_EQ(s0.path_position, o.path_position) << what;
      expect_within(scan(stop, r.limits, r.limits.v, r.limits.omega, 2000), r.limits,
                    "stop " + what);
      if (::testing::Test::HasFailure()) return;
      for (int k = 0; k <= 200; ++k) {
        const TrajectoryState q = stop.at(stop.duration() * k / 200);
        worst_off_path =
            std::max(worst_off_path, distance_to_original(*tr, q.pose.position(), q.path_position));
      }
      const TrajectoryState end = stop.at(stop.duration());
      ASSERT_EQ(end.velocity, Twist2{}) << what;
      // Braking time: v / a (+ the jerk ramps) when the whole stop is on one line.
      const auto& el = tr->path().elements();
      const std::size_t e0 = tr->path().element_at(o.path_position);
      const std::size_t e1 = tr->path().element_at(end.path_position);
      const double v = o.velocity.linear().norm();
      // Jerk: ramping a full +a down to -a and back up costs at most 2.5 a / j.
      const double bound = v / r.limits.a + (jerk ? 2.5 * r.limits.a / r.limits.jerk : 0.0);
      if (!el.empty() && e0 == e1 && el[e0].kind == PathElement::Kind::kLine && v > 0) {
        ++on_line;
        ASSERT_LE(stop.translation_optimum(), bound * (1 + 1e-9) + 1e-12) << what;
      }
      if (v > 1) worst_stop_ratio = std::max(worst_stop_ratio, stop.translation_optimum() / bound);
      const AxisLimits rot = r.limits.rotation();
      ASSERT_LE(stop.rotation_optimum(),
                std::abs(o.velocity.omega) / rot.a + (jerk ? 2.5 * rot.a / rot.j : 0.0) + 1e-9)
          << what;

      // Resume from where the stop ended, on the same geometry, to the goal.
      auto res = resume_along(stop, end.path_position, end.pose.phi);
      ASSERT_TRUE(res) << what << ": " << res.error();
      const TrajectoryState r0 = res->at(0);
      ASSERT_LE((r0.pose.position() - end.pose.position()).norm(), 1e-9) << what;
      ASSERT_EQ(r0.pose.phi, end.pose.phi) << what;
      ASSERT_EQ(r0.velocity, Twist2{}) << what;
      expect_within(scan(*res, r.limits, r.limits.v, r.limits.omega, 2000), r.limits,
                    "resume " + what);
      if (::testing::Test::HasFailure()) return;
      for (int k = 0; k <= 200; ++k) {
        const TrajectoryState q = res->at(res->duration() * k / 200);
        worst_off_path =
            std::max(worst_off_path, distance_to_original(*tr, q.pose.position(), q.path_position));
      }
      const TrajectoryState goal = res->at(res->duration());
      ASSERT_EQ(goal.pose.x, r.to.x) << what;
      ASSERT_EQ(goal.pose.y, r.to.y) << what;
      ASSERT_NEAR(angle_diff(goal.pose.phi, r.to.phi), 0.0, 1e-9) << what;
      ASSERT_EQ(goal.velocity, Twist2{}) << what;
      ASSERT_NEAR(goal.path_position, tr->path().length(), 1e-9) << what;
    }
    std::printf(
        "  pause (%s): max distance to the original path %.3g mm; %d stops within one "
        "line all within v/a%s; worst stop time / that bound overall %.3f\n",
        jerk ? "jerk" : "trapezoid", worst_off_path, on_line, jerk ? " + 2.5 a/j" : "",
        worst_stop_ratio);
    EXPECT_LE(worst_off_path, 1e-6);
  }
}

TEST(Online, ResumeRejectsBadInput) {
  auto tr = plan_trajectory({{0, 0, 0}, {}, {1000, 0, 0}, {}});
  ASSERT_TRUE(tr);
  EXPECT_FALSE(resume_along(*tr, -5, 0));
  EXPECT_FALSE(resume_along(*tr, 1001, 0));
  EXPECT_FALSE(resume_along(*tr, NAN, 0));
  EXPECT_FALSE(resume_along(*tr, 10, INFINITY));
  auto ok = resume_along(*tr, 400, 0.5);
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->at(0).path_position, 400);
  EXPECT_EQ(ok->at(ok->duration()).pose.x, 1000);
  EXPECT_NEAR(ok->at(ok->duration()).pose.phi, 0.0, 1e-12);  // back the short way
}

TEST(Online, SegmentSpeedCapsHold) {
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> pos(-2000, 2000), u(0, 1);
  for (int i = 0; i < mecanum::testing::sweep(600); ++i) {
    TrajectoryRequest r;
    r.limits.jerk = i % 2 ? Limits::kDefaultJerk : 0.0;
    r.from = {pos(rng), pos(rng), 0};
    r.to = {pos(rng), pos(rng), 1};
    for (int k = 0; k < 1 + i % 4; ++k) r.via.push_back({pos(rng), pos(rng)});
    r.blend_radius = 20 + 300 * u(rng);
    for (std::size_t k = 0; k <= r.via.size(); ++k) r.segment_speed.push_back(20 + 200 * u(rng));
    if (i % 3) {
      const double dir = 7 * u(rng), w = std::min(r.limits.v, r.segment_speed[0]) * u(rng);
      r.initial_velocity = {w * std::cos(dir), w * std::sin(dir), 0};
    }
    auto tr = plan_trajectory(r);
    ASSERT_TRUE(tr) << i << ": " << tr.error();
    // The polyline, its first segment starting where the lead-in joins it.
    std::vector<Vec2> pts{tr->path().point_at(tr->lead_in_length())};
    pts.insert(pts.end(), r.via.begin(), r.via.end());
    pts.push_back(r.to.position());
    auto seg_dist = [&](Vec2 p, std::size_t k) {
      const Vec2 a = pts[k], d = pts[k + 1] - pts[k];
      const double t = std::clamp((p - a).dot(d) / d.norm_sq(), 0.0, 1.0);
      return (a + d * t - p).norm();
    };
    // Oracle: follow the polyline segment by segment as the trajectory
    // progresses. On segment q's line (distance <= 1e-6) the speed is <=
    // cap[q]; in between (blends after q) <= the largest of the next caps —
    // weaker than the rule (the lower cap), but independent of the blend
    // geometry. The lead-in belongs to the first segment.
    std::size_t q = 0;
    for (int k = 0; k <= 3000; ++k) {
      const TrajectoryState s = tr->at(tr->duration() * k / 3000);
      const double speed = s.velocity.linear().norm();
      double allowed = r.segment_speed[0];
      if (s.path_position > tr->lead_in_length()) {
        const Vec2 p = s.pose.position();
        // (A short segment's line may be used up by its two blends: look two ahead.)
        if (seg_dist(p, q) > 1e-6)
          for (std::size_t n = q + 1; n < std::min(q + 3, pts.size() - 1); ++n)
            if (seg_dist(p, n) <= 1e-6) {
              q = n;
              break;
            }
        allowed = r.segment_speed[q];
        if (seg_dist(p, q) > 1e-6)
          for (std::size_t n = q + 1; n < std::min(q + 3, pts.size() - 1); ++n)
            allowed = std::max(allowed, r.segment_speed[n]);
      }
      ASSERT_LE(speed, allowed * (1 + 1e-9) + 1e-9) << "case " << i << " t " << k;
    }
  }
  TrajectoryRequest bad{{0, 0, 0}, {{500, 0}}, {500, 500, 0}, {}};
  bad.segment_speed = {100};
  EXPECT_FALSE(plan_trajectory(bad));  // one cap per segment
  bad.segment_speed = {100, 0};
  EXPECT_FALSE(plan_trajectory(bad));
  bad.segment_speed = {100, NAN};
  EXPECT_FALSE(plan_trajectory(bad));
  // A capped second leg: it reaches its cap exactly and takes longer.
  TrajectoryRequest capped{{0, 0, 0}, {{1000, 0}}, {1000, 1000, 0}, {}};
  auto fast = plan_trajectory(capped);
  capped.segment_speed = {200, 50};
  auto slow = plan_trajectory(capped);
  ASSERT_TRUE(fast && slow);
  EXPECT_GT(slow->duration(), fast->duration() + 10);
  EXPECT_NEAR(slow->at(slow->duration() - 5).velocity.linear().norm(), 50, 1e-9);
}
