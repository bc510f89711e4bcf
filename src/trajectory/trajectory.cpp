#include "trajectory/trajectory.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <tuple>
#include <utility>

#include <fmt/format.h>

#include "core/angle.hpp"
#include "trajectory/lead_in.hpp"
#include "trajectory/path_speed.hpp"
#include "trajectory/profile1d.hpp"

namespace mecanum {
namespace {

/// The elements before the rest of a point-to-point path, on the stack: a
/// lead line, a back line at a cusp, up to 4 turn elements, the exit line.
using LeadElements = std::array<PathElement, 7>;

/// How far above the limits a start state may be (estimates, rounding); it is
/// braked down at the limits. More is a request error.
constexpr double kOverLimit = 0.01;

/// One blend bound per point of from -> via... -> to (mm; 0: blend_tolerance alone).
std::vector<double> point_bounds(const TrajectoryRequest& req) {
  std::vector<double> b(req.via.size() + 2, 0.0);
  std::copy(req.via_tolerance.begin(), req.via_tolerance.end(), b.begin() + 1);
  return b;
}

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.phi);
}
bool finite(const Twist2& t) {
  return std::isfinite(t.vx) && std::isfinite(t.vy) && std::isfinite(t.omega);
}

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Evaluations after the seeds: the turning speed (after the grid) and the
/// curved braking's share (after three around the analytic estimate).
constexpr int kTurnSteps = 4;
constexpr int kCurvedStepsTrapezoid = 3, kCurvedStepsJerk = 6, kCurvedStepsRamps = 2;

/// Brent's minimisation of f on [lo, hi] (safeguarded parabolic
/// interpolation, golden-section steps where a parabola is not trusted),
/// starting from the best known point x (value fx) and up to two more known
/// points (x1, f1), (x2, f2) — pass x for unknown ones — so that the first
/// step can already be parabolic. `evaluations` calls of f; returns the best
/// point and its value. Durations are smooth in the searched parameter
/// where the geometry is feasible (infinite where not), so the parabolic
/// steps converge in a few evaluations where golden section needs many.
template <class F>
std::pair<double, double> brent_minimum(F&& f, double lo, double hi, double x, double fx, double x1,
                                        double f1, double x2, double f2, int evaluations) {
  constexpr double kC = 0.3819660112501051;  // 2 - golden ratio
  double w = x1, fw = f1, v = x2, fv = f2;
  if (fv < fw) std::swap(v, w), std::swap(fv, fw);
  double d = hi - lo, e = d;  // last step and the one before (large: a first parabola is tried)
  for (int it = 0; it < evaluations; ++it) {
    const double m = 0.5 * (lo + hi), tol = 1e-9 * std::abs(x) + 1e-12;
    if (hi - lo <= 4.0 * tol) break;
    bool parabolic = false;
    if (std::abs(e) > tol && std::isfinite(fx) && std::isfinite(fw) && std::isfinite(fv) &&
        w != x && v != x && v != w) {
      const double r = (x - w) * (fx - fv);
      double q = (x - v) * (fx - fw);
      double p = (x - v) * q - (x - w) * r;
      q = 2.0 * (q - r);
      if (q > 0.0) p = -p;
      q = std::abs(q);
      if (std::abs(p) < std::abs(0.5 * q * e) && p > q * (lo - x) && p < q * (hi - x)) {
        e = d;
        d = p / q;
        parabolic = true;
      }
    }
    if (!parabolic) {
      e = (x >= m ? lo : hi) - x;
      d = kC * e;
    }
    const double u = x + (std::abs(d) >= tol ? d : std::copysign(tol, d));
    const double fu = f(u);
    if (fu <= fx) {
      (u >= x ? lo : hi) = x;
      v = w, fv = fw, w = x, fw = fx, x = u, fx = fu;
    } else {
      (u < x ? lo : hi) = u;
      if (fu <= fw || w == x) {
        v = w, fv = fw, w = u, fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u, fv = fu;
      }
    }
  }
  return {x, fx};
}

/// Bounds over a jerk-limited braking (path speed v >= 0) that size a
/// clothoid (curvature kappa = c s from its start) run during it. Along the
/// path the acceleration is (v', kappa v^2) and the jerk
/// (v'' - kappa^2 v^3, c v^3 + 3 kappa v v'), so with
/// n >= v (v^2 + 3 s |v'|) (where v' <= 0 the two terms cancel: their larger
/// one), t >= s^2 v^3, m >= s v^2 and A >= |v'| over the braking:
/// |jerk|^2 <= (jt + c^2 t)^2 + (c n)^2, |acceleration|^2 <= A^2 + (c m)^2.
/// Taken piecewise (each constant-jerk segment in eight pieces: s rises, |v'|
/// is linear in each, v quadratic) so that they are rigorous yet close to the
/// true maxima. nullopt when the braking reverses.
struct BendBounds {
  double n = 0.0, t = 0.0, m = 0.0, A = 0.0;
};
std::optional<BendBounds> braking_bend_bounds(const MotionProfile& brk) {
  constexpr int kPieces = 8;
  BendBounds b;
  const auto& segs = brk.segments();
  if (segs.empty()) return std::nullopt;
  const double v_tol = -1e-9 * std::abs(segs[0].v0);  // the stop's rounding
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const auto& g = segs[i];
    const double len = (i + 1 < segs.size() ? segs[i + 1].t0 : brk.duration()) - g.t0;
    if (!(len > 0.0)) continue;
    auto state = [&](double dt) {
      return AxisState{g.p0 + dt * (g.v0 + dt * (g.a0 / 2 + dt * g.j / 6)),
                       g.v0 + dt * (g.a0 + dt * g.j / 2), g.a0 + dt * g.j};
    };
    AxisState lo = state(0.0);
    for (int k = 1; k <= kPieces; ++k) {
      const double ta = len * (k - 1) / kPieces, tb = len * k / kPieces;
      const AxisState hi = state(tb);
      if (lo.v < v_tol || hi.v < v_tol) return std::nullopt;  // not a braking along one way
      double vmax = std::max(lo.v, hi.v);
      if (g.j != 0.0) {  // the velocity's extremum inside the piece (v' = 0)
        const double tv = -g.a0 / g.j;
        if (tv > ta && tv < tb) vmax = std::max(vmax, state(tv).v);
      }
      const double amax = std::max(std::abs(lo.a), std::abs(hi.a)), smax = hi.p;
      const double cross = 3.0 * smax * amax;
      const double both =
          std::max(lo.a, hi.a) > 0.0 ? vmax * vmax + cross : std::max(vmax * vmax, cross);
      b.n = std::max(b.n, vmax * both);
      b.t = std::max(b.t, smax * smax * vmax * vmax * vmax);
      b.m = std::max(b.m, smax * vmax * vmax);
      b.A = std::max(b.A, amax);
      lo = hi;
    }
  }
  return b;
}

/// The sharpest such clothoid within |acceleration| <= a and |jerk| <= j
/// when the braking's own (tangential) jerk is jt < j; 0 when there is no room.
double braking_bend_rate(const BendBounds& b, double a, double j, double jt) {
  if (!(b.A < a) || !(jt < j) || !(b.n > 0.0)) return 0.0;
  // (jt + x t)^2 + x n^2 = j^2 for x = c^2: the positive root (stable form).
  const double q = 2.0 * jt * b.t + b.n * b.n, r = j * j - jt * jt;
  const double c = std::sqrt(2.0 * r / (q + std::sqrt(q * q + 4.0 * b.t * b.t * r)));
  return b.m > 0.0 ? std::min(c, std::sqrt(a * a - b.A * b.A) / b.m) : c;
}

/// The translation of an online plan: path and arc length over time.
struct Translation {
  Path path;
  MotionProfile s;
  double lead_in = 0.0;
};

/// Plans the translation from a moving start (|v0| > 0): candidates keep the
/// direction of travel, brake on a lead-in line to a turning speed w, turn at
/// constant speed w toward the first target, then follow the polyline. The
/// fastest of a few w (plus going straight when the target is dead ahead, and
/// braking to rest at a cusp, which always works) wins.
class OnlinePlanner {
 public:
  OnlinePlanner(const TrajectoryRequest& req, BlendShape shape)
      : req_(req), shape_(shape), lim_(req.limits.translation()) {
    const Vec2 v0 = req.initial_velocity.linear();
    w0_ = v0.norm();
    u_ = v0 / w0_;
    start_ = req.from.position();
    target_ = req.via.empty() ? req.to.position() : req.via.front();
    cap0_ = req.segment_speed.empty() ? kInf : req.segment_speed.front();
    // Jerk: bring the tangential acceleration to zero first (a ramp).
    at_ = consistent_acceleration(w0_, req.initial_acceleration.linear().dot(u_),
                                  {std::max(lim_.v, w0_), lim_.a, lim_.j}, true);
    if (at_ != 0.0) {
      t_reset_ = std::abs(at_) / lim_.j;
      const double sj = at_ > 0 ? -lim_.j : lim_.j;
      d_reset_ = t_reset_ * (w0_ + t_reset_ * (at_ / 2 + t_reset_ * sj / 6));
      w1_ = w0_ + at_ * std::abs(at_) / (2.0 * lim_.j);
    } else {
      w1_ = w0_;
    }
    wmax_ = std::min({w1_, lim_.v, cap0_});
  }

  Result<Translation> plan() {
    using R = Result<Translation>;
    const Vec2 d = target_ - start_;
    const double along = d.dot(u_), across = u_.cross(d);
    // Candidates are compared by their durations (closed forms point to
    // point, no path or profile built) and only the winner is built.
    enum class Pick { kNone, kStraight, kTurn, kReverse, kCusp, kCurved };
    Pick pick = Pick::kNone;
    double best_t = kInf;
    std::optional<Translation> ahead;
    if (along > 0.0 && std::abs(across) <= 1e-9 * along) ahead = straight();
    if (ahead) pick = Pick::kStraight, best_t = ahead->s.duration();
    double best_w = -1.0;
    if (wmax_ > 1e-6 * lim_.v) {
      double turn_t;
      std::tie(best_w, turn_t) = fastest_speed([&](double w) { return turn_time(w); }, wmax_);
      if (best_w > 0.0 && turn_t < best_t) pick = Pick::kTurn, best_t = turn_t;
    }
    double rev_w = -1.0;
    if (lim_.j > 0.0 && along < ramp_length(0.0)) {
      // Target behind the stopping point (jerk limits): reversing through
      // zero speed, the turning speed searched like the turn's. (Behind the
      // point where braking straight would stop, not only behind the start:
      // a goal a few mm ahead of a fast start is still reached by coming back.)
      double rev_t;
      std::tie(rev_w, rev_t) =
          fastest_speed([&](double w) { return reverse_time(w); }, std::min(lim_.v, cap0_));
      if (rev_w > 0.0 && rev_t < best_t) pick = Pick::kReverse, best_t = rev_t;
    }
    double curve_theta = 0.0, curve_side = 0.0;
    const double t_cusp = cusp_time();
    if (best_t >= t_cusp || pick == Pick::kReverse) {
      if (t_cusp <= best_t) pick = Pick::kCusp, best_t = t_cusp;
      // Braking straight to rest is the best of the turns (hairpins, goals
      // close behind): brake on a curve toward the goal's side instead, which
      // lands the stop nearer the goal. Golden section over the share of the
      // acceleration spent on turning.
      // The best share is tiny when the goal is nearly straight behind: search
      // log(theta). Point to point the stop should land on the goal's side;
      // through via points the blend at the first one matters too: both sides.
      const double th_max = std::min(1.3, std::acos(std::min(1.0, std::abs(at_) / lim_.a)));
      const double goal_side = u_.cross(target_ - start_) >= 0.0 ? 1.0 : -1.0;
      // Seed: for small theta the braking takes t0 (1 + theta^2 / 2) and the
      // stop moves sideways by s0 theta / 3 (the clothoid turns by tan theta),
      // shortening the distance D to the target by that times |y| / D (y: the
      // target's offset across u); the rest-to-rest time falls by 1 / v_peak
      // per mm, so the optimum is near theta = s0 |y| / (3 t0 D v_peak).
      const double s0 = ramp_length(0.0), t0 = prefix_time(0.0);
      const Vec2 S0 = start_ + u_ * s0;
      const double D0 = (target_ - S0).norm(), y0 = std::abs(u_.cross(target_ - S0));
      const double v_peak = std::min(std::min(lim_.v, cap0_), std::sqrt(lim_.a * D0));
      double seed = D0 > 0.0 && t0 > 0.0 ? s0 * y0 / (3.0 * t0 * D0 * v_peak) : 0.0;
      if (lim_.j > 0.0) {
        // Jerk: the curvature on the plateau is also bounded by the jerk
        // (curved_shape); a larger theta than the one where that bound takes
        // over only slows the braking.
        const BrakeTiming bt = brake_timing(w0_, at_, {std::max(w0_, lim_.v), lim_.a, lim_.j});
        const double L = 0.5 * (bt.s2 - bt.s1), v1 = bt.v1;
        // Too slow for a plateau: bend over the whole braking instead, its
        // tangential jerk lowered to j cos(theta) (braking_bend_rate). For
        // small theta that costs t0 theta^2 / 4 and moves the stop sideways by
        // c s0^3 / 6 with c ~ j theta / sqrt(n^2 + 2 j t) (the bounds at
        // theta = 0), worth |y| / (D v_peak) per mm: the optimum is twice the
        // gain rate over t0. (A turn at constant low speed loses there: the
        // jerk bounds its curvature rate by j / w^3.)
        bend_ramps_ = bt.reverses || !(bt.tp > 0.0);
        if (bend_ramps_ && at_ == 0.0) {
          // From rest acceleration the braking at jerk j cos(theta) is the one
          // at j with time stretched by k = cos(theta)^-1/2: v the same, s and
          // t by k, v' by 1 / k; so n stays, t grows by k^2, m by k, A / k.
          const auto b0 = braking_bend_bounds(brake(w0_, 0.0, bend_limits(0.0)));
          if (b0) bend0_ = *b0;
        }
        if (bend_ramps_ && D0 > 0.0 && t0 > 0.0) {
          const double n = bend0_.n > 0.0 ? std::sqrt(bend0_.n * bend0_.n + 2.0 * lim_.j * bend0_.t)
                                          : 2.5 * w0_ * w0_ * w0_;
          const double gain = y0 * lim_.j * s0 * s0 * s0 / (6.0 * n * D0 * v_peak);
          seed = 2.0 * gain / t0;
        } else if (L > 0.0 && v1 > 0.0) {
          const double k1 = v1 * v1 * v1, k2 = k1 / L + 3.0 * v1 * lim_.a;
          const double kp = 2.0 * lim_.j / (k2 + std::sqrt(k2 * k2 + 4.0 * k1 * lim_.j));
          seed = std::min(seed, std::asin(std::min(1.0, kp * v1 * v1 / lim_.a)));
        }
      }
      const double lo = std::log(1e-5), hi = std::log(bend_ramps_ ? 1.3 : th_max);
      for (double side : {goal_side, -goal_side}) {
        if (side != goal_side && req_.via.empty()) break;
        auto f = [&](double x) { return curved_time(std::exp(x), side); };
        const double x0 = std::clamp(std::log(std::max(seed, 1e-300)), lo + 0.5, hi - 0.5);
        const double xa = x0 - 0.5, xb = x0 + 0.5;
        const double f0 = f(x0), fa = f(xa), fb = f(xb);
        // The best of the three, the others as parabola support; the
        // bracket: between the neighbours of the best (or to the range end).
        double x = x0, fx = f0, x1 = xa, f1 = fa, x2 = xb, f2 = fb, b_lo = xa, b_hi = xb;
        if (fa < fx && fa <= fb) {
          x = xa, fx = fa, x1 = x0, f1 = f0, b_lo = lo, b_hi = x0;
        } else if (fb < fx) {
          x = xb, fx = fb, x2 = x0, f2 = f0, b_lo = x0, b_hi = hi;
        }
        if (!std::isfinite(fx)) b_lo = lo, b_hi = hi;  // nothing feasible near the seed
        std::tie(x, fx) = brent_minimum(f, b_lo, b_hi, x, fx, x1, f1, x2, f2,
                                        lim_.j <= 0.0 ? kCurvedStepsTrapezoid
                                        : bend_ramps_ ? kCurvedStepsRamps
                                                      : kCurvedStepsJerk);
        if (fx < best_t)
          pick = Pick::kCurved, best_t = fx, curve_theta = std::exp(x), curve_side = side;
      }
    }
    std::optional<Translation> best;
    switch (pick) {
      case Pick::kStraight:
        best = std::move(ahead);
        break;
      case Pick::kTurn:
        best = turn(best_w);
        break;
      case Pick::kReverse:
        best = reverse(rev_w);
        break;
      case Pick::kCurved:
        best = curved_cusp(curve_theta, curve_side);
        break;
      case Pick::kCusp:
      case Pick::kNone:
        break;
    }
    // The winner as built must take what its estimate said (the estimates are
    // closed forms of the same construction; a geometry that rounds apart
    // near a degenerate case must not make the plan slower than braking).
    if (best && !(best->s.duration() <= best_t * (1.0 + 1e-9) + 1e-9)) best.reset();
    if (!best) best = cusp();  // braking to rest first: feasible wherever the rest is
    if (!best) return R::fail("no feasible trajectory from this moving state");
    return R::ok(std::move(*best));
  }

 private:
  /// Lead-in ramp: from (w0, at) to speed w with zero acceleration.
  [[nodiscard]] double ramp_length(double w) const {
    return d_reset_ + ramp_distance(w1_, w, lim_);
  }
  [[nodiscard]] MotionProfile::Builder prefix(double w) const {
    MotionProfile::Builder b;
    b.start_velocity(w0_);
    if (at_ != 0.0) b.phase(t_reset_, at_, at_ > 0 ? -lim_.j : lim_.j);
    // One ramp w1 -> w (jerk-limited with a plateau, or constant a).
    const double dv = std::abs(w - w1_), sg = w >= w1_ ? 1.0 : -1.0;
    if (dv > 0.0) {
      if (lim_.j <= 0.0) {
        b.phase(dv / lim_.a, sg * lim_.a);
      } else if (dv >= lim_.a * lim_.a / lim_.j) {
        const double tj = lim_.a / lim_.j;
        b.phase(tj, 0.0, sg * lim_.j);
        b.phase(dv / lim_.a - tj, sg * lim_.a);
        b.phase(tj, sg * lim_.a, -sg * lim_.j);
      } else {
        const double tj = std::sqrt(dv / lim_.j);
        b.phase(tj, 0.0, sg * lim_.j);
        b.phase(tj, sg * lim_.j * tj, -sg * lim_.j);
      }
    }
    return b;
  }
  [[nodiscard]] double prefix_time(double w) const { return t_reset_ + ramp_time(w1_, w, lim_); }

  /// The rest of the polyline from `p` (through the via points after the first
  /// target) with its blends and caps.
  [[nodiscard]] Result<Path> rest_from(Vec2 p, bool skip_first) const {
    std::vector<Vec2> pts{p};
    std::vector<double> caps;
    std::vector<double> bounds = point_bounds(req_);  // p stands for from
    if (!req_.via.empty()) {
      pts.insert(pts.end(), req_.via.begin(), req_.via.end());
      if (skip_first) {
        pts.erase(pts.begin() + 1);
        bounds.erase(bounds.begin() + 1);
      }
    }
    if (!skip_first || !req_.via.empty()) pts.push_back(req_.to.position());
    bounds.resize(pts.size());
    if (!req_.segment_speed.empty())
      caps.assign(req_.segment_speed.begin() + (skip_first ? 1 : 0), req_.segment_speed.end());
    if (caps.size() + 1 != pts.size()) caps.clear();
    return Path::through(pts, req_.blend_radius, shape_, req_.blend_tolerance, caps, bounds);
  }

  /// Lead-in line from the start to S (length ramp_length(w)).
  [[nodiscard]] PathElement lead_line(double len) const {
    PathElement l;
    l.length = len;
    l.start = start_;
    l.dir = u_;
    l.speed_cap = kInf;  // the lead-in brakes down to the caps
    return l;
  }

  [[nodiscard]] Result<Translation> finish(Path path, double s_from, double w,
                                           double lead_in) const {
    using R = Result<Translation>;
    auto rest = profile_along(path, lim_, s_from, w);
    if (!rest) return R::fail(rest.error());
    MotionProfile::Builder b = prefix(w);
    b.append(rest->shifted(-s_from));
    const double length = path.length();
    return R::ok({std::move(path), b.finish({length, 0.0, 0.0}), lead_in});
  }

  /// Target dead ahead: the straight polyline itself, braking on its first line.
  std::optional<Translation> straight() const {
    auto path = rest_from(start_, false);
    if (!path || path->elements().empty()) return std::nullopt;
    const double d = prefix(wmax_).state().p;
    if (d > path->elements().front().length) return std::nullopt;
    auto t = finish(std::move(*path), d, wmax_, 0.0);
    if (!t) return std::nullopt;
    return std::move(*t);
  }

  /// Duration of the turn candidate at speed w (point to point: closed form;
  /// with via points: the full speed profile of the rest).
  double turn_time(double w) const {
    const double d = ramp_length(w);
    if (req_.via.empty()) {
      const auto tn = turn_lengths(start_ + u_ * d, u_, target_, w, req_.limits);
      if (!tn) return kInf;
      return prefix_time(w) + tn->first / w + exit_time(tn->second, w);
    }
    auto t = turn(w);
    return t ? t->s.duration() : kInf;
  }

  /// Time on the exit line of length L, entered at speed w, to rest at its end.
  double exit_time(double L, double w) const {
    const double vl = std::min(lim_.v, cap0_);
    if (lim_.j <= 0.0) {  // closed form of time_optimal_profile(L, w, 0).duration()
      if (L < w * w / (2.0 * lim_.a) * (1.0 - 1e-12)) return kInf;
      const double vp = std::clamp(std::sqrt(lim_.a * L + 0.5 * w * w), w, vl);
      const double ramps = (vp * vp - w * w) / (2.0 * lim_.a) + vp * vp / (2.0 * lim_.a);
      return (2.0 * vp - w) / lim_.a + std::max(0.0, L - ramps) / vp;
    }
    return time_optimal_duration(L, w, 0.0, {vl, lim_.a, lim_.j});
  }

  /// Jerk limits, a target behind: reverse through zero speed without
  /// stopping. Along u the velocity runs one jerk-limited ramp from |v0| to
  /// -w, its acceleration staying at the limit through zero speed (braking
  /// to rest first would ramp it to zero and back up: 2 a / j lost); the path
  /// goes out along u and comes back on the same line (a cusp where the path
  /// speed is zero but the acceleration vector -A u is continuous), then
  /// turns toward the target at speed w. The path-speed profile is |v| of the
  /// ramp: its phases mirrored after the zero crossing. Returns the builder
  /// and the distances out and back.
  struct Reversal {
    MotionProfile::Builder b;
    double out = 0.0, back = 0.0;
  };
  [[nodiscard]] Reversal reversal(double w) const {
    struct Phase {
      double dt, a0, j;
    };
    std::array<Phase, 4> ph{};
    std::size_t n = 0;
    if (at_ != 0.0) ph[n++] = {t_reset_, at_, at_ > 0 ? -lim_.j : lim_.j};
    const double dv = w1_ + w, tj_full = lim_.a / lim_.j;
    if (dv >= lim_.a * tj_full) {
      ph[n++] = {tj_full, 0.0, -lim_.j};
      ph[n++] = {dv / lim_.a - tj_full, -lim_.a, 0.0};
      ph[n++] = {tj_full, -lim_.a, lim_.j};
    } else {
      const double tj = std::sqrt(dv / lim_.j);
      ph[n++] = {tj, 0.0, -lim_.j};
      ph[n++] = {tj, -lim_.j * tj, lim_.j};
    }
    Reversal r;
    r.b.start_velocity(w0_);
    double v = w0_;  // along u
    bool crossed = false;
    for (std::size_t i = 0; i < n; ++i) {
      const auto [dt, a0, j] = ph[i];
      if (crossed) {
        r.b.phase(dt, -a0, -j);
        continue;
      }
      const double v_end = v + dt * (a0 + dt * j / 2);
      if (v_end > 0.0) {
        r.b.phase(dt, a0, j);
        v = v_end;
        continue;
      }
      // Zero speed within this phase: the smallest root of v + a0 t + j t^2 / 2.
      double t0 = dt;
      if (j == 0.0) {
        t0 = a0 < 0.0 ? -v / a0 : dt;
      } else {
        const double disc = std::max(0.0, a0 * a0 - 2.0 * j * v);
        const double q = -0.5 * (a0 + std::copysign(std::sqrt(disc), a0 == 0.0 ? 1.0 : a0));
        double best = dt;
        for (double root : {q / (0.5 * j), q != 0.0 ? v / q : dt})
          if (root > 0.0 && root < best) best = root;
        t0 = best;
      }
      t0 = std::clamp(t0, 0.0, dt);
      r.b.phase(t0, a0, j);
      r.out = r.b.state().p;
      r.b.phase(dt - t0, -(a0 + j * t0), -j);
      crossed = true;
    }
    if (!crossed) r.out = r.b.state().p;
    r.back = r.b.state().p - r.out;
    return r;
  }
  /// The fastest speed in (0, vmax] for a candidate whose duration at speed w
  /// is duration(w): a coarse grid, then Brent refinement around its best
  /// point, bracketed by the best grid point's neighbours (below the lowest
  /// grid speed: half of it) and seeded with the three best known (duration
  /// is smooth in w where the geometry is feasible). {w, duration}; w < 0:
  /// no grid speed was feasible.
  template <class Duration>
  std::pair<double, double> fastest_speed(Duration&& duration, double vmax) const {
    static constexpr double kGrid[] = {1.0, 0.5, 0.2};
    constexpr int kN = std::size(kGrid);
    double best_w = -1.0, best_t = kInf, grid_t[kN];
    auto eval = [&](double w) {  // keeps the best probe, also Brent's
      const double t = duration(w);
      if (t < best_t) best_t = t, best_w = w;
      return t;
    };
    for (int i = 0; i < kN; ++i) grid_t[i] = eval(kGrid[i] * vmax);
    if (best_w <= 0.0) return {best_w, best_t};
    int i = 0;
    while (i + 1 < kN && kGrid[i] * vmax != best_w) ++i;
    const double hi = i > 0 ? kGrid[i - 1] * vmax : best_w;
    const double lo = i + 1 < kN ? kGrid[i + 1] * vmax : 0.5 * best_w;
    const int j1 = i == 0 ? 1 : i == kN - 1 ? kN - 2 : i - 1;
    const int j2 = i == 0 ? 2 : i == kN - 1 ? kN - 3 : i + 1;
    brent_minimum(eval, lo, hi, best_w, best_t, kGrid[j1] * vmax, grid_t[j1], kGrid[j2] * vmax,
                  grid_t[j2], kTurnSteps);
    return {best_w, best_t};
  }
  /// Duration of the reversal candidate at speed w (point to point: closed
  /// forms; with via points: the built candidate).
  double reverse_time(double w) const {
    if (!req_.via.empty()) {
      auto t = reverse(w);
      return t ? t->s.duration() : kInf;
    }
    const double net = d_reset_ + ramp_distance(w1_, -w, lim_);
    const auto tn = turn_lengths(start_ + u_ * net, -u_, target_, w, req_.limits);
    if (!tn) return kInf;
    return t_reset_ + ramp_time(w1_, -w, lim_) + tn->first / w + exit_time(tn->second, w);
  }
  /// Point to point after a turn toward the target (from turn() and
  /// reverse()): constant speed w through the turn, then one 1-D profile on
  /// the exit line (what turn_time/reverse_time evaluated), without the
  /// general pass. `lead` holds n elements up to the turn's end, b the
  /// profile up to the turn's start.
  std::optional<Translation> exit_to_target(LeadElements& lead, std::size_t n, const Turn& tn,
                                            MotionProfile::Builder b, double w,
                                            double lead_in) const {
    auto line =
        time_optimal_profile(tn.exit_length, w, 0.0, {std::min(lim_.v, cap0_), lim_.a, lim_.j});
    if (!line) return std::nullopt;
    PathElement exit = lead_line(tn.exit_length);
    exit.start = tn.join;
    exit.dir = tn.exit_dir;
    exit.speed_cap = cap0_;
    lead[n++] = exit;
    Path path = Path::joined(start_, std::span(lead.data(), n), Path{}, req_.to.position());
    b.cruise(tn.length / w);
    b.append(*line);
    const double length = path.length();
    return Translation{std::move(path), b.finish({length, 0.0, 0.0}), lead_in};
  }
  std::optional<Translation> reverse(double w) const {
    Reversal r = reversal(w);
    if (!(r.out > 0.0 && r.back > 0.0)) return std::nullopt;
    const Vec2 C = start_ + u_ * r.out, S = C - u_ * r.back;
    auto tn = turn_toward(S, -u_, target_, w, req_.limits);
    if (!tn) return std::nullopt;
    LeadElements lead;
    std::size_t n = 0;
    lead[n++] = lead_line(r.out);
    PathElement back = lead_line(r.back);
    back.start = C;
    back.dir = -u_;
    back.stop_before = true;  // the cusp: zero path speed, the acceleration goes on
    lead[n++] = back;
    for (int i = 0; i < tn->count; ++i) {
      tn->elements[i].speed_cap = cap0_;
      lead[n++] = tn->elements[i];
    }
    const double s_turn = r.out + r.back, lead_in = s_turn + tn->length;
    if (req_.via.empty()) return exit_to_target(lead, n, *tn, std::move(r.b), w, lead_in);
    auto rest = rest_from(tn->join, false);
    if (!rest) return std::nullopt;
    Path path = Path::joined(start_, std::span(lead.data(), n), *rest, req_.to.position());
    auto s = profile_along(path, lim_, s_turn, w);
    if (!s) return std::nullopt;
    r.b.append(s->shifted(-s_turn));
    const double length = path.length();
    return Translation{std::move(path), r.b.finish({length, 0.0, 0.0}), lead_in};
  }

  std::optional<Translation> turn(double w) const {
    // The lead-in ends exactly where the integrated ramp does (so that no
    // sample of the ramp falls onto the next element by rounding).
    const double d = prefix(w).state().p;
    const Vec2 S = start_ + u_ * d;
    auto tn = turn_toward(S, u_, target_, w, req_.limits);
    if (!tn) return std::nullopt;
    LeadElements lead;
    std::size_t n = 0;
    if (d > 0.0) lead[n++] = lead_line(d);
    for (int i = 0; i < tn->count; ++i) {
      tn->elements[i].speed_cap = cap0_;
      lead[n++] = tn->elements[i];
    }
    if (req_.via.empty()) return exit_to_target(lead, n, *tn, prefix(w), w, d + tn->length);
    auto rest = rest_from(tn->join, false);
    if (!rest) return std::nullopt;
    Path path = Path::joined(start_, std::span(lead.data(), n), *rest, req_.to.position());
    auto t = finish(std::move(path), d, w, d + tn->length);
    if (!t) return std::nullopt;
    return std::move(*t);
  }

  /// Point to point after a stop at `stop` (where `lead[0, n)` ends, reached
  /// at rest by `b`): the straight line from there to the goal from rest, a
  /// closed-form 1-D profile (no speed pass over a one-line path).
  Translation rest_to_goal(LeadElements& lead, std::size_t n, MotionProfile::Builder b,
                           Vec2 stop) const {
    const Vec2 goal = req_.to.position();
    double s_stop = 0.0;
    for (std::size_t i = 0; i < n; ++i) s_stop += lead[i].length;
    const double dist = (goal - stop).norm();
    if (dist > 1e-9) {  // as Path::through: no line between coincident points
      PathElement line = lead_line(dist);
      line.start = stop;
      line.dir = (goal - stop) / dist;
      line.speed_cap = cap0_;
      line.stop_before = n > 0;  // a cusp: the path reverses here
      lead[n++] = line;
    }
    Path path = Path::joined(start_, std::span(lead.data(), n), Path{}, goal);
    AxisLimits l = lim_;
    l.v = std::min(l.v, cap0_);
    b.append(rest_to_rest(dist, l));
    const double length = path.length();
    return Translation{std::move(path), b.finish({length, 0.0, 0.0}), s_stop};
  }

  /// Brake to rest along the direction of travel, then the polyline from there.
  std::optional<Translation> cusp() const {
    MotionProfile::Builder pre = prefix(0.0);
    const double d = pre.state().p;
    const Vec2 S = start_ + u_ * d;
    if (req_.via.empty()) {
      LeadElements lead;
      std::size_t n = 0;
      if (d > 0.0) lead[n++] = lead_line(d);
      return rest_to_goal(lead, n, std::move(pre), S);
    }
    auto rest = rest_from(S, false);
    if (!rest) return std::nullopt;
    const PathElement lead = lead_line(d);
    Path path =
        Path::joined(start_, std::span(&lead, d > 0.0 ? 1 : 0), *rest, req_.to.position(), true);
    auto t = finish(std::move(path), d, 0.0, d);
    if (!t) return std::nullopt;
    return std::move(*t);
  }

  /// Duration of the straight cusp candidate (point to point: closed form).
  double cusp_time() const {
    if (!req_.via.empty()) {
      auto c = cusp();
      return c ? c->s.duration() : kInf;
    }
    const Vec2 S = start_ + u_ * ramp_length(0.0);
    AxisLimits l = lim_;
    l.v = std::min(l.v, cap0_);
    return prefix_time(0.0) + rest_to_rest_duration((target_ - S).norm(), l);
  }

  /// Braking on a curve toward one side: tangential deceleration
  /// A = a cos(theta), the normal acceleration kappa v^2 <= a sin(theta).
  ///  - Trapezoidal: one clothoid from the start (curvature 0, so no jump in
  ///    the acceleration's direction), kappa = c s; c from the peak of s v^2.
  ///  - Jerk: the jerk ramps of the braking run on lines (full tangential
  ///    jerk) and a symmetric clothoid pair fills the plateau of constant
  ///    deceleration, where the tangential jerk is zero and the jerk vector's
  ///    curvature terms |v^3 (c - kappa^2) + 3 kappa v A| may use all of j.
  /// The search needs only the duration and the stop point (closed-form
  /// braking, no elements or profile: curved_shape); curved() builds the
  /// braking profile and the elements, their lengths taken from the
  /// integrated profile so that path and profile meet exactly.
  struct CurvedShape {
    double duration = 0.0, A = 0.0;
    double s1 = 0.0, L = 0.0, s2 = 0.0, s_end = 0.0;  ///< jerk: line, clothoid pair, line
    double sharp = 0.0;                               ///< clothoid curvature rate
    Vec2 mid, d, B, stop;  ///< jerk: pair middle, exit direction, pair end; the stop
  };
  /// With `segs` (the built braking's segments) the plateau is taken from
  /// them, else from the closed form.
  std::optional<CurvedShape> curved_shape(double theta, double side,
                                          const MotionProfile* built) const {
    if (!(theta > 0.0)) return std::nullopt;
    CurvedShape c;
    const Vec2 left{-u_.y, u_.x};
    if (bend_ramps_) {
      // Jerk, no plateau: one clothoid over the whole braking (its jerk j cos(theta)).
      const double jt = lim_.j * std::cos(theta);
      std::optional<BendBounds> b;
      if (built) {
        b = braking_bend_bounds(*built);
        c.duration = built->duration(), c.s_end = built->end().p;
      } else if (at_ == 0.0 && bend0_.n > 0.0) {
        const double k2 = lim_.j / jt, k = std::sqrt(k2);  // the stretch (bend0_)
        b = BendBounds{bend0_.n, bend0_.t * k2, bend0_.m * k, bend0_.A / k};
        const BrakeTiming bt = brake_timing(w0_, at_, bend_limits(theta));
        c.duration = bt.duration, c.s_end = bt.stop;
      } else {
        const MotionProfile brk = brake(w0_, at_, bend_limits(theta));
        b = braking_bend_bounds(brk);
        c.duration = brk.duration(), c.s_end = brk.end().p;
      }
      if (!b || !(c.s_end > 0.0)) return std::nullopt;
      c.sharp = std::min(braking_bend_rate(*b, lim_.a, lim_.j, jt), kPi / (c.s_end * c.s_end));
      if (!(c.sharp > 0.0)) return std::nullopt;
      const Vec2 q = clothoid_point(c.sharp, c.s_end);
      c.stop = start_ + u_ * q.x + left * (side * q.y);
      return c;
    }
    c.A = lim_.a * std::cos(theta);
    const double an = lim_.a * std::sin(theta);
    const BrakeTiming bt = brake_timing(w0_, at_, {std::max(w0_, lim_.v), c.A, lim_.j});
    c.duration = bt.duration;
    double v1 = bt.v1;
    c.s1 = bt.s1, c.s2 = bt.s2, c.s_end = bt.stop;
    if (built) {
      c.s_end = built->end().p;
      const auto& segs = built->segments();
      // The plateau: the segment with zero jerk at -A.
      std::size_t k = 0;
      while (k < segs.size() && !(segs[k].j == 0.0 && segs[k].a0 < 0.0)) ++k;
      if (lim_.j > 0.0) {
        if (k + 1 >= segs.size()) return std::nullopt;
        c.s1 = segs[k].p0, v1 = segs[k].v0, c.s2 = segs[k + 1].p0;
      }
    }
    if (!(c.s_end > 0.0)) return std::nullopt;
    if (lim_.j <= 0.0) {
      // max of s v^2 (v^2 = w0^2 - 2 A s) is w0^4 / (8 A); the turn stays <= pi / 2.
      const double peak = w0_ * w0_ * w0_ * w0_ / (8.0 * c.A);
      c.sharp = std::min(an / peak, kPi / (c.s_end * c.s_end));
      const Vec2 q = clothoid_point(c.sharp, c.s_end);
      c.stop = start_ + u_ * q.x + left * (side * q.y);
      return c;
    }
    if (bt.reverses || !(bt.tp > 0.0)) return std::nullopt;  // no plateau to bend on
    c.L = 0.5 * (c.s2 - c.s1);
    if (!(c.L > 0.0)) return std::nullopt;
    // Peak curvature kp = c L: kp v1^2 <= an; v1^3 (c + kp^2) + 3 kp v1 A <= j.
    const double k1 = v1 * v1 * v1, k2 = v1 * v1 * v1 / c.L + 3.0 * v1 * c.A;
    const double kp = std::min({an / (v1 * v1), 0.5 * kPi / c.L,
                                2.0 * lim_.j / (k2 + std::sqrt(k2 * k2 + 4.0 * k1 * lim_.j))});
    c.sharp = kp / c.L;
    // The pair is symmetric about its middle: the second half is the first
    // mirrored, so one clothoid point gives the middle and the far end.
    const Vec2 q = clothoid_point(c.sharp, c.L);
    c.mid = start_ + u_ * (c.s1 + q.x) + left * (side * q.y);
    c.d = rotate(u_, side * c.sharp * c.L * c.L);  // the pair turns by c L^2
    c.B = c.mid + c.d * q.x - Vec2{-c.d.y, c.d.x} * (side * q.y);
    c.stop = c.B + c.d * (c.s_end - c.s2);
    return c;
  }
  /// The braking's limits when bending by theta: the deceleration lowered to
  /// a cos(theta) (room for the normal acceleration on the plateau), or with
  /// jerk and no plateau the tangential jerk lowered to j cos(theta).
  [[nodiscard]] AxisLimits bend_limits(double theta) const {
    const double v = std::max(w0_, lim_.v);
    if (bend_ramps_) return {v, lim_.a, lim_.j * std::cos(theta)};
    return {v, lim_.a * std::cos(theta), lim_.j};
  }
  struct Curved {
    Vec2 stop;
    MotionProfile brake;
    LeadElements el;
    std::size_t n = 0;
  };
  std::optional<Curved> curved(double theta, double side) const {
    Curved c;
    c.brake = brake(w0_, at_, bend_limits(theta));
    const auto sh = curved_shape(theta, side, &c.brake);
    if (!sh) return std::nullopt;
    c.stop = sh->stop;
    PathElement e;
    e.kind = PathElement::Kind::kClothoid;
    e.turn = side;
    e.kappa_rate = sh->sharp;
    e.dir = e.anchor_dir = u_;
    if (lim_.j <= 0.0 || bend_ramps_) {
      e.length = sh->s_end;
      e.start = e.anchor = start_;
      c.el[c.n++] = e;
      return c;
    }
    PathElement line;
    line.start = start_;
    line.dir = u_;
    line.length = sh->s1;
    line.speed_cap = kInf;
    if (sh->s1 > 0.0) c.el[c.n++] = line;
    e.length = sh->L;
    e.start = e.anchor = start_ + u_ * sh->s1;
    c.el[c.n++] = e;
    PathElement out = e;
    out.leaving = true;
    out.anchor = sh->B;
    out.anchor_dir = -sh->d;
    out.start = sh->mid;
    out.dir = e.tangent_at(sh->L);
    c.el[c.n++] = out;
    line.start = sh->B;
    line.dir = sh->d;
    line.length = sh->s_end - sh->s2;
    c.el[c.n++] = line;
    return c;
  }
  double curved_time(double theta, double side) const {
    if (!req_.via.empty()) {
      auto t = curved_cusp(theta, side);
      return t ? t->s.duration() : kInf;
    }
    const auto c = curved_shape(theta, side, nullptr);
    if (!c) return kInf;
    AxisLimits l = lim_;
    l.v = std::min(l.v, cap0_);
    return c->duration + rest_to_rest_duration((target_ - c->stop).norm(), l);
  }
  std::optional<Translation> curved_cusp(double theta, double side) const {
    auto c = curved(theta, side);
    if (!c) return std::nullopt;
    MotionProfile::Builder b;
    b.start_velocity(w0_);
    b.append(c->brake);
    if (req_.via.empty()) return rest_to_goal(c->el, c->n, std::move(b), c->stop);
    auto rest = rest_from(c->stop, false);
    if (!rest) return std::nullopt;
    Path path =
        Path::joined(start_, std::span(c->el.data(), c->n), *rest, req_.to.position(), true);
    // The lead-in's own length (the sum of its elements) is where the rest starts.
    const double s_stop = path.elements()[c->n - 1].s0 + path.elements()[c->n - 1].length;
    auto s = profile_along(path, lim_, s_stop, 0.0);
    if (!s) return std::nullopt;
    b.append(s->shifted(-s_stop));
    const double length = path.length();
    return Translation{std::move(path), b.finish({length, 0.0, 0.0}), s_stop};
  }

  const TrajectoryRequest& req_;
  BlendShape shape_;
  AxisLimits lim_;
  double w0_ = 0, w1_ = 0, wmax_ = 0, at_ = 0, t_reset_ = 0, d_reset_ = 0, cap0_ = kInf;
  bool bend_ramps_ = false;  ///< curved braking over the ramps (jerk, no plateau)
  BendBounds bend0_;         ///< their bounds at theta = 0 (from rest acceleration)
  Vec2 u_, start_, target_;
};

/// Heading from (0, omega0, alpha0) to rest at dphi + k 2 pi, whichever k is
/// fastest: moving, the goal heading nearest to where braking would end (and
/// its neighbour on the other side of that point) can be quicker than turning
/// back. Going on past the stopping point and coming back to it both take
/// longer the farther the goal heading lies from it, so the nearest goal
/// heading on each side of it are the only candidates — with a matched
/// acceleration (jerk) to_rest first ramps it to zero, which moves its
/// stopping point, so there both neighbours are tried.
MotionProfile heading_online(double dphi, double omega0, double alpha0, const AxisLimits& rot) {
  const double sg = (omega0 > 0.0 || (omega0 == 0.0 && alpha0 >= 0.0)) ? 1.0 : -1.0;
  const double stop = sg * brake_timing(sg * omega0, sg * alpha0, rot).stop;
  const double k0 = std::round((stop - dphi) / kTwoPi);
  MotionProfile best = to_rest(dphi + k0 * kTwoPi, omega0, alpha0, rot);
  auto consider = [&](double k) {
    MotionProfile p = to_rest(dphi + k * kTwoPi, omega0, alpha0, rot);
    if (p.duration() < best.duration()) best = std::move(p);
  };
  if (consistent_acceleration(omega0, alpha0, rot, false) == 0.0) {
    consider(dphi + k0 * kTwoPi >= stop ? k0 - 1.0 : k0 + 1.0);
  } else {
    consider(k0 - 1.0);
    consider(k0 + 1.0);
  }
  return best;
}

std::string validate(const TrajectoryRequest& req) {
  if (std::string e = req.limits.validate(); !e.empty()) return e;
  if (!finite(req.from)) return "start pose is not finite";
  if (!finite(req.to)) return "goal pose is not finite";
  if (!finite(req.initial_velocity)) return "initial velocity is not finite";
  if (!finite(req.initial_acceleration)) return "initial acceleration is not finite";
  const double v = req.initial_velocity.linear().norm(), w = std::abs(req.initial_velocity.omega);
  if (v > req.limits.v * (1.0 + kOverLimit))
    return fmt::format("initial speed {} mm/s is above the limit {} mm/s (more than 1 %)", v,
                       req.limits.v);
  if (w > req.limits.omega * (1.0 + kOverLimit))
    return fmt::format("initial turn rate {} rad/s is above the limit {} rad/s (more than 1 %)", w,
                       req.limits.omega);
  if (!req.segment_speed.empty()) {
    if (req.segment_speed.size() != req.via.size() + 1)
      return fmt::format("{} segment speed caps given, the path has {} segments",
                         req.segment_speed.size(), req.via.size() + 1);
    for (double c : req.segment_speed)
      if (!(c > 0.0)) return fmt::format("segment speed cap must be > 0 mm/s (got {})", c);
  }
  if (!req.via_tolerance.empty()) {
    if (req.via_tolerance.size() != req.via.size())
      return fmt::format("{} via tolerances given for {} via points", req.via_tolerance.size(),
                         req.via.size());
    for (double c : req.via_tolerance)
      if (!(c >= 0.0) || !std::isfinite(c))
        return fmt::format("via tolerance must be >= 0 mm (got {})", c);
  }
  return {};
}

}  // namespace

Result<Trajectory> plan_trajectory(const TrajectoryRequest& req) {
  using R = Result<Trajectory>;
  if (std::string e = validate(req); !e.empty()) return R::fail(e);

  const BlendShape shape = req.limits.jerk > 0.0 ? BlendShape::kClothoid : BlendShape::kArc;
  const AxisLimits lin = req.limits.translation(), rot = req.limits.rotation();
  const bool moving = req.initial_velocity.linear().norm() > 0.0;
  const bool turning =
      req.initial_velocity.omega != 0.0 || (rot.j > 0.0 && req.initial_acceleration.omega != 0.0);
  Trajectory traj;
  traj.phi0_ = req.from.phi;
  traj.v0_ = req.initial_velocity;
  traj.limits_ = req.limits;
  const double dphi = angle_diff(req.to.phi, req.from.phi);

  bool straight = false;
  if (moving) {
    auto t = OnlinePlanner(req, shape).plan();
    if (!t) return R::fail(t.error());
    traj.path_ = std::move(t->path);
    traj.s_ = std::move(t->s);
    traj.lead_in_ = t->lead_in;
    traj.t_translation_ = traj.s_.duration();
  } else {
    std::vector<Vec2> points;
    if (!req.via.empty()) {
      points.reserve(req.via.size() + 2);
      points.push_back(req.from.position());
      points.insert(points.end(), req.via.begin(), req.via.end());
      points.push_back(req.to.position());
    }
    const Vec2 ends[2] = {req.from.position(), req.to.position()};
    auto path =
        req.via.empty()
            ? Path::through(ends, req.blend_radius, shape, req.blend_tolerance, req.segment_speed)
            : Path::through(points, req.blend_radius, shape, req.blend_tolerance, req.segment_speed,
                            point_bounds(req));
    if (!path) return R::fail(path.error());
    traj.path_ = std::move(*path);
    straight = traj.path_.elements().size() <= 1;
    if (straight) {
      AxisLimits l = lin;
      if (!req.segment_speed.empty()) l.v = std::min(l.v, req.segment_speed.front());
      traj.t_translation_ = rest_to_rest_duration(traj.path_.length(), l);
    } else {
      auto s = profile_along(traj.path_, lin);
      if (!s) return R::fail(s.error());
      traj.s_ = std::move(*s);
      traj.t_translation_ = traj.s_.duration();
    }
  }
  if (turning) {
    traj.heading_ =
        heading_online(dphi, req.initial_velocity.omega, req.initial_acceleration.omega, rot);
    traj.t_rotation_ = traj.heading_.duration();
  } else {
    traj.t_rotation_ = rest_to_rest_duration(dphi, rot);
  }
  traj.duration_ = std::max(traj.t_translation_, traj.t_rotation_);

  // A part that starts at rest is stretched to the common duration (as
  // without an initial state); a moving one keeps its optimum and holds.
  if (!moving) {
    if (straight) {
      AxisLimits l = lin;
      if (!req.segment_speed.empty()) l.v = std::min(l.v, req.segment_speed.front());
      auto s = rest_to_rest_in(traj.path_.length(), traj.duration_, l);
      if (!s) return R::fail(s.error());
      traj.s_ = std::move(*s);
    } else if (traj.t_translation_ < traj.duration_) {
      // Rotation is the bottleneck: run the whole path uniformly slower.
      traj.s_ = traj.s_.slowed_by(traj.duration_ / traj.t_translation_);
    }
  }
  if (!turning) {
    auto h = rest_to_rest_in(dphi, traj.duration_, rot);
    if (!h) return R::fail(h.error());
    traj.heading_ = std::move(*h);
  }
  traj.goal_ = {req.to.x, req.to.y, req.from.phi + traj.heading_.end().p};
  return R::ok(std::move(traj));
}

TrajectoryState Trajectory::at(double t) const {
  // At and after the end both parts report their exact end state together.
  const bool done = !(t < duration_);
  const AxisState s = done ? s_.end() : s_.at(t);
  const AxisState h = done ? heading_.end() : heading_.at(t);
  TrajectoryState out;
  out.path_position = s.p;
  out.pose.phi = phi0_ + h.p;
  out.velocity.omega = h.v;
  out.acceleration.omega = h.a;
  const auto& el = path_.elements();
  if (el.empty()) {
    out.pose.x = path_.start().x;
    out.pose.y = path_.start().y;
    return out;
  }
  const std::size_t idx = el.size() == 1 ? 0 : path_.element_at(s.p);
  const PathElement& e = el[idx];
  const double ds = std::clamp(s.p - e.s0, 0.0, e.length);
  // The exact goal at the end of the path (no rounding from start + dir * length).
  const Vec2 p = s.p >= path_.length() ? path_.end() : e.point_at(ds);
  auto motion_along = [&s](const PathElement& m, double dm, Vec2& v, Vec2& a) {
    if (m.kind == PathElement::Kind::kLine) {
      v = m.dir * s.v;
      a = m.dir * s.a;
    } else {
      const Vec2 u = m.tangent_at(dm);
      v = u * s.v;
      a = u * s.a + Vec2{-u.y, u.x} * (m.curvature_at(dm) * s.v * s.v);  // + centripetal
    }
  };
  Vec2 v, a;
  motion_along(e, ds, v, a);
  // At a stop (sharp corner, cusp) the path may turn back: still braking
  // means still moving along the element before, speeding up again along the
  // element after, even where rounding puts s a hair past or short of the
  // stop (the position stays where s is, which is continuous there; else the
  // velocity and acceleration would point the wrong way for microseconds).
  if (el.size() > 1) {
    const double tol = 1e-9 * (1.0 + s.p);
    if (idx > 0 && e.stop_before && s.a < 0.0 && s.p - e.s0 <= tol)
      motion_along(el[idx - 1], el[idx - 1].length, v, a);
    else if (idx + 1 < el.size() && el[idx + 1].stop_before && s.a > 0.0 &&
             el[idx + 1].s0 - s.p <= tol)
      motion_along(el[idx + 1], 0.0, v, a);
  }
  out.pose.x = p.x;
  out.pose.y = p.y;
  out.velocity.vx = v.x;
  out.velocity.vy = v.y;
  out.acceleration.vx = a.x;
  out.acceleration.vy = a.y;
  // The start velocity exactly as given (dir * |v| may differ in the last bit).
  if (!done && t <= 0.0) out.velocity = v0_;
  return out;
}

}  // namespace mecanum
