#include "trajectory/lead_in.hpp"

#include <cmath>
#include <type_traits>
#include <utility>

#include "core/units.hpp"

namespace mecanum {
namespace {

/// Sizing a turn for constant speed w: peak curvature and clothoid sharpness.
struct Sizing {
  double radius;     ///< arc radius (1 / peak curvature)
  double sharpness;  ///< clothoid curvature rate, 1/mm^2 (0 = no clothoids)
};

Sizing size_for(double w, const Limits& lim) {
  // A hair faster than w, so that the caps recomputed from the geometry
  // (path_speed) never come out below w by rounding.
  const double ws = w * (1.0 + 1e-9);
  if (lim.jerk <= 0.0) return {ws * ws / lim.a, 0.0};
  // At constant speed |jerk| = w^3 sqrt(c^2 + kappa^4): split j evenly
  // between the sharpness term and the curvature term.
  const double share = lim.jerk / (std::sqrt(2.0) * ws * ws * ws);
  const double kappa = std::min(lim.a / (ws * ws), std::sqrt(share));
  return {1.0 / kappa, share};
}

struct TurnSize {
  double length = 0.0, exit_length = 0.0;
};

/// The turn (kBuild: with its elements; else only its lengths, without
/// constructing any element — candidates are evaluated many times).
template <bool kBuild>
std::optional<std::conditional_t<kBuild, Turn, TurnSize>> solve(Vec2 start, Vec2 dir, Vec2 target,
                                                                double speed, const Limits& lim) {
  if (!(speed > 0.0)) return std::nullopt;
  const Vec2 n{-dir.y, dir.x};
  const Vec2 dq = target - start;
  const double side = dq.dot(n) >= 0.0 ? 1.0 : -1.0;  // turn toward the target's side
  // Local frame: x along dir, y toward the target's side (the turn is to the left).
  const Vec2 q{dq.dot(dir), side * dq.dot(n)};
  auto world = [&](Vec2 p) { return start + dir * p.x + n * (side * p.y); };
  auto world_dir = [&](double th) { return dir * std::cos(th) + n * (side * std::sin(th)); };

  const Sizing sz = size_for(speed, lim);
  const double R = sz.radius, c = sz.sharpness;
  const double lt = c > 0.0 ? 1.0 / (R * c) : 0.0;  // clothoid length to reach 1 / R
  const double th_t = 0.5 * c * lt * lt;            // heading change of one clothoid
  const Vec2 E = lt > 0.0 ? clothoid_point(c, lt) : Vec2{};
  const Vec2 C = lt > 0.0 ? E + Vec2{-std::sin(th_t), std::cos(th_t)} * R : Vec2{0.0, R};
  const double rho = C.y, xc = C.x;
  const Vec2 qc = q - C;
  const double D = qc.norm();
  if (!(D > rho * (1.0 + 1e-9))) return std::nullopt;
  // Tangent point T on the rho-circle (the exit line turns left around C):
  // T - C = rho / D^2 * R(-gamma) qc with cos gamma = rho / D, sin gamma =
  // tangent / D, so one atan2 (of the exit direction) is the only trig call.
  const double tangent = std::sqrt(D * D - rho * rho);
  const double k = rho / (D * D);
  const Vec2 T = C + Vec2{qc.x * rho + qc.y * tangent, qc.y * rho - qc.x * tangent} * k;
  const Vec2 exit_dir = (q - T) / tangent;
  double delta = std::atan2(exit_dir.y, exit_dir.x);
  if (delta < 0.0) delta += kTwoPi;
  // A target on the line ahead, put a rounding hair to the wrong side of the
  // tangent, would ask for a full loop (never faster than braking); the
  // candidate's estimate and its build might round apart. No such turn.
  if (delta > kTwoPi * (1.0 - 1e-6)) return std::nullopt;

  std::conditional_t<kBuild, Turn, TurnSize> t;
  [[maybe_unused]] auto push = [&](PathElement e) {
    if constexpr (kBuild) {
      e.s0 = t.length;
      t.length += e.length;
      t.elements[t.count++] = e;
    }
  };
  if (delta >= 2.0 * th_t) {
    if (tangent < xc) return std::nullopt;
    const double arc = delta - 2.0 * th_t;
    if constexpr (!kBuild) {
      t.length = 2.0 * lt + R * arc;
      t.exit_length = tangent - xc;
      return t;
    } else {
      const Vec2 J = T + exit_dir * xc;
      PathElement e;
      e.turn = side;
      if (lt > 0.0) {
        e.kind = PathElement::Kind::kClothoid;
        e.length = lt;
        e.kappa_rate = c;
        e.start = e.anchor = start;
        e.dir = e.anchor_dir = dir;
        push(e);
      }
      if (arc > 0.0) {
        PathElement a;
        a.kind = PathElement::Kind::kArc;
        a.turn = side;
        a.radius = R;
        a.length = R * arc;
        a.start = world(E);
        a.dir = world_dir(th_t);
        a.centre = world(C);
        push(a);
      }
      if (lt > 0.0) {
        const double th_e = th_t + arc;
        e.leaving = true;
        e.anchor = world(J);
        e.anchor_dir = -world_dir(delta);
        e.start = world(C + Vec2{std::sin(th_e), -std::cos(th_e)} * R);
        e.dir = world_dir(th_e);
        push(e);
      }
      t.join = world(J);
      t.exit_dir = world_dir(delta);
      t.exit_length = tangent - xc;
      return t;
    }
  }
  // Too small a turn for the arc: a symmetric clothoid pair of sharpness c
  // around a virtual corner P = (e, 0), whose footprint f(deflection) must fit
  // between the start and P. Fixed-point iteration e <- f(deflection(e)) from
  // below (fast for the small deflections that lead here), then a margin so
  // that the pair starts at or after `start` and its exit line passes exactly
  // through the target.
  auto footprint = [&](double dp) {
    const Vec2 unit = clothoid_point(dp, 1.0);
    return std::sqrt(dp / c) * (unit.x + unit.y * std::tan(0.5 * dp));
  };
  double e = 0.0;
  for (int it = 0; it < 60; ++it) {
    const double dp = std::atan2(q.y, q.x - e);
    if (!(dp < 0.5 * kPi)) return std::nullopt;
    const double next = footprint(dp);
    const bool done = std::abs(next - e) <= 1e-12 * (1.0 + next);
    e = next;
    if (done) break;
  }
  e = e * (1.0 + 1e-9) + 1e-9;
  const double dp = std::atan2(q.y, q.x - e);
  if (!(dp > 0.0 && dp < 0.5 * kPi)) return std::nullopt;
  if (dp * c > 1.0 / (R * R)) return std::nullopt;  // the pair's peak curvature must stay <= 1 / R
  const double f = footprint(dp);
  const Vec2 P{e, 0.0};
  const double to_target = (q - P).norm();
  if (f > e || f > to_target) return std::nullopt;
  const double lh = std::sqrt(dp / c);
  if constexpr (!kBuild) {
    t.length = (e - f) + 2.0 * lh;
    t.exit_length = to_target - f;
    return t;
  } else {
    if (e - f > 0.0) {
      PathElement l;
      l.length = e - f;
      l.start = start;
      l.dir = dir;
      push(l);
    }
    PathElement in;
    in.kind = PathElement::Kind::kClothoid;
    in.turn = side;
    in.length = lh;
    in.kappa_rate = dp / (lh * lh);
    in.anchor = in.start = world({e - f, 0.0});
    in.anchor_dir = in.dir = dir;
    push(in);
    const Vec2 d{std::cos(dp), std::sin(dp)};
    PathElement out = in;
    out.leaving = true;
    out.anchor = world(P + d * f);
    out.anchor_dir = -world_dir(dp);
    out.start = in.point_at(lh);
    out.dir = in.tangent_at(lh);
    push(out);
    t.join = world(P + d * f);
    t.exit_dir = world_dir(dp);
    t.exit_length = to_target - f;
    return t;
  }
}

}  // namespace

std::optional<Turn> turn_toward(Vec2 start, Vec2 dir, Vec2 target, double speed,
                                const Limits& lim) {
  return solve<true>(start, dir, target, speed, lim);
}

std::optional<std::pair<double, double>> turn_lengths(Vec2 start, Vec2 dir, Vec2 target,
                                                      double speed, const Limits& lim) {
  const auto t = solve<false>(start, dir, target, speed, lim);
  if (!t) return std::nullopt;
  return std::pair{t->length, t->exit_length};
}

}  // namespace mecanum
