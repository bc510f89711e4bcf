// Pause and resume along a trajectory's own geometry: Trajectory::stop_at and
// resume_along (declared in trajectory.hpp).
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/angle.hpp"
#include "core/units.hpp"
#include "trajectory/path_speed.hpp"
#include "trajectory/profile1d.hpp"
#include "trajectory/trajectory.hpp"

namespace mecanum {
namespace {

/// Arcs are braked in slices of at most this angle, each at the deceleration
/// the friction circle leaves at its (faster) entry speed.
constexpr double kBrakeSlice = kPi / 32;

/// The fastest jerk-limited change from (v, a) down to (v1, 0): a brake in a
/// frame moving at v1.
MotionProfile brake_to(double v, double a, double v1, const AxisLimits& lim) {
  const MotionProfile rel = brake(v - v1, a, lim);
  MotionProfile::Builder b;
  b.start_velocity(v);
  for (std::size_t i = 0; i < rel.segments().size(); ++i) {
    const auto& seg = rel.segments()[i];
    const double end = i + 1 < rel.segments().size() ? rel.segments()[i + 1].t0 : rel.duration();
    b.phase(end - seg.t0, seg.a0, seg.j);
  }
  return b.finish({b.state().p, v1, 0.0});
}

/// Farthest position of brake(v, a, lim) from its start (v > 0): a braking
/// that reverses (jerk, decelerating hard at low speed) first passes its end.
double brake_reach(double v, double a, const AxisLimits& lim) {
  const BrakeTiming bt = brake_timing(v, a, lim);
  if (!bt.reverses) return bt.stop;
  const double am = std::clamp(a, -lim.a, lim.a), j = lim.j;
  const double t = (-am - std::sqrt(std::max(0.0, am * am - 2.0 * j * v))) / j;  // speed zero
  return t * (v + t * (am / 2 + t * j / 6));
}

/// Arc length over time: brake along `path` from (p, v, a) to rest. `fits`
/// is cleared where the braking would pass the end of a line that it must
/// not leave (a reversing braking whose farthest point lies beyond it).
MotionProfile stop_along(const Path& path, double p, double v, double a, const AxisLimits& lim,
                         bool& fits) {
  fits = true;
  MotionProfile::Builder b(1.0, {p, 0.0, 0.0});
  b.start_velocity(v);
  const bool jerk = lim.j > 0.0;
  const auto& el = path.elements();
  for (std::size_t i = path.element_at(p); i < el.size() && v > 0.0; ++i) {
    const PathElement& e = el[i];
    const double rem = e.s0 + e.length - b.state().p;
    if (!(rem > 0.0)) continue;
    // On the last element the original itself stops at the very end, so the
    // stop needs all of it: rounding must not make it "too short".
    const double room = i + 1 == el.size() ? rem * (1.0 + 1e-6) : rem;
    if (e.kind == PathElement::Kind::kLine) {
      if (!jerk) {
        if (v * v <= 2.0 * lim.a * room) {
          b.phase(v / lim.a, -lim.a);
          v = 0.0;
          break;
        }
        const double v_out = std::sqrt(v * v - 2.0 * lim.a * rem);
        b.phase((v - v_out) / lim.a, -lim.a);
        v = v_out;
        continue;
      }
      const MotionProfile full = brake(v, a, lim);
      const bool reach_ok = brake_reach(v, a, lim) <= room;
      if (full.end().p <= room && reach_ok) {
        b.append(full);
        v = 0.0;
        break;
      }
      if (!reach_ok && v + a * std::abs(a) / (2.0 * lim.j) <= 0.0) fits = false;
      // The line is too short to stop on: leave it as slowly as it allows,
      // with zero acceleration (the next element is curved or another line).
      auto dist = [&](double v1) { return brake_to(v, a, v1, lim).end().p; };
      // Search below the speed where a ramp of a to zero alone ends (above it
      // the change would need a reversal of the acceleration: not monotone).
      double hi = 0.0, lo = std::max(0.0, v + a * std::abs(a) / (2.0 * lim.j));
      for (int it = 0; it < 100 && lo - hi > 1e-12 * std::max(1.0, lo); ++it) {
        const double mid = 0.5 * (lo + hi);
        (dist(mid) <= rem ? lo : hi) = mid;
      }
      const MotionProfile part = brake_to(v, a, lo, lim);
      b.append(part);
      if (lo > 0.0) b.cruise(std::max(0.0, rem - part.end().p) / lo);
      v = lo;
      a = 0.0;
      continue;
    }
    if (jerk) {
      // Curves are run at constant speed with jerk limits (as planned): coast.
      b.cruise(rem / v);
      continue;
    }
    // Curve, trapezoidal: per slice the largest deceleration the friction
    // circle leaves at the slice's entry speed and its largest curvature (the
    // speed only falls within it; a clothoid's curvature is monotone, so its
    // largest value on a slice is at one end).
    const double arc_len = e.kind == PathElement::Kind::kArc ? e.radius : 1.0 / e.max_curvature();
    const int slices = std::max(1, static_cast<int>(std::ceil(rem / arc_len / kBrakeSlice)));
    const double ds = rem / slices, start = e.length - rem;
    for (int k = 0; k < slices && v > 0.0; ++k) {
      const double kappa = std::max(std::abs(e.curvature_at(start + k * ds)),
                                    std::abs(e.curvature_at(start + (k + 1) * ds)));
      const double an = kappa * v * v;
      const double dec = std::sqrt(std::max(0.0, lim.a * lim.a - an * an));
      const double slice_room = i + 1 == el.size() && k + 1 == slices ? ds * (1.0 + 1e-6) : ds;
      if (dec > 0.0 && v * v <= 2.0 * dec * slice_room) {
        b.phase(v / dec, -dec);
        v = 0.0;
        break;
      }
      if (dec > 0.0) {
        const double v_out = std::sqrt(v * v - 2.0 * dec * ds);
        b.phase((v - v_out) / dec, -dec);
        v = v_out;
      } else {
        b.cruise(ds / v);
      }
    }
  }
  const double end = std::min(b.state().p, path.length());
  return b.finish({end, 0.0, 0.0});
}

/// Time at which `plan` reaches arc length s (bisection; plan's position is
/// monotone).
double time_at(const MotionProfile& plan, double s, double lo) {
  double hi = plan.duration();
  for (int it = 0; it < 100 && hi - lo > 1e-13 * (1.0 + hi); ++it) {
    const double mid = 0.5 * (lo + hi);
    (plan.at(mid).p < s ? lo : hi) = mid;
  }
  return hi;
}

/// True when `stop` is nowhere faster than `plan` where it enters an element
/// (the points where a sharper curve or a stop can begin): then every curve
/// ahead is entered no faster than the plan entered it, which was feasible.
bool below_plan(const MotionProfile& stop, const MotionProfile& plan, const Path& path,
                double t_plan) {
  const double p0 = stop.at(0).p, p1 = stop.end().p;
  for (const PathElement& e : path.elements()) {
    if (e.s0 <= p0 || e.s0 >= p1) continue;
    const double mine = stop.at(time_at(stop, e.s0, 0.0)).v;
    const double theirs = plan.at(time_at(plan, e.s0, t_plan)).v;
    if (mine > theirs * (1.0 + 1e-9) + 1e-9) return false;
  }
  return true;
}

/// The stop from time t of `plan` along `path`: our own braking where it
/// stays below the plan at every element entry; otherwise follow the plan
/// (valid by construction) to the next line and try braking from there. The
/// plan's own rest (a cusp, a sharp corner, the goal) ends it at the latest.
MotionProfile stop_from(const MotionProfile& plan, const Path& path, double t,
                        const AxisLimits& lim) {
  const auto& el = path.elements();
  double t_cur = t;
  for (int attempt = 0; attempt < 64; ++attempt) {
    const AxisState st = plan.at(t_cur);
    if (!(st.v > 0.0)) break;
    bool fits = true;
    MotionProfile own = stop_along(path, st.p, st.v, st.a, lim, fits);
    if (fits && below_plan(own, plan, path, t_cur)) {
      if (t_cur == t) return own;
      const MotionProfile lead = plan.window(t, t_cur);
      MotionProfile::Builder b(1.0, {lead.at(0).p, 0.0, 0.0});
      b.start_velocity(lead.at(0).v);
      b.append(lead.shifted(-lead.at(0).p));
      b.append(own.shifted(-st.p));
      return b.finish(own.end());
    }
    // Follow the plan to the start of the next line after this element —
    // beyond a cusp that the plan passes with nonzero acceleration (a
    // reversal through zero speed): no stop can end there.
    std::size_t k = path.element_at(st.p) + 1;
    for (;;) {
      while (k < el.size() && el[k].kind != PathElement::Kind::kLine) ++k;
      if (k >= el.size()) break;
      t_cur = time_at(plan, el[k].s0, t_cur);
      // (With jerk limits a plan at rest has zero acceleration: the state
      // near the cusp, rounding aside, tells the two apart.)
      const bool through =
          lim.j > 0.0 && el[k].stop_before && std::abs(plan.at(t_cur).a) > 1e-6 * lim.a;
      if (!through) break;
      ++k;
    }
    if (k >= el.size()) break;
  }
  // Follow the plan to its next rest.
  double t_rest = plan.duration();
  for (const auto& seg : plan.segments())
    if (seg.t0 > t && std::abs(seg.v0) <= 1e-9 * std::max(1.0, lim.v) &&
        (lim.j <= 0.0 || seg.a0 == 0.0)) {  // not a reversal through zero speed
      t_rest = seg.t0;
      break;
    }
  return plan.window(t, t_rest);
}

}  // namespace

Trajectory Trajectory::stop_at(double t, double brake_a) const {
  Trajectory out = *this;
  const TrajectoryState st = at(t);
  const bool done = !(t < duration_);
  const AxisState s = done ? s_.end() : s_.at(t);
  const AxisState h = done ? heading_.end() : heading_.at(t);
  out.phi0_ = st.pose.phi;
  out.v0_ = st.velocity;
  out.lead_in_ = lead_in_;
  const AxisLimits rot = limits_.rotation();
  AxisLimits lin = limits_.translation();
  if (std::isfinite(brake_a) && brake_a > lin.a) {
    lin.j *= brake_a / lin.a;
    lin.a = brake_a;
  }
  out.s_ = s.v > 0.0 ? stop_from(s_, path_, t, lin)
                     : MotionProfile::Builder(1.0, {s.p, 0.0, 0.0}).finish({s.p, 0.0, 0.0});
  out.heading_ = h.v != 0.0 || h.a != 0.0 ? brake(h.v, h.a, rot) : MotionProfile::rest();
  out.t_translation_ = out.s_.duration();
  out.t_rotation_ = out.heading_.duration();
  out.duration_ = std::max(out.t_translation_, out.t_rotation_);
  return out;
}

Result<Trajectory> resume_along(const Trajectory& original, double s, double phi_now) {
  using R = Result<Trajectory>;
  const Path& path = original.path();
  if (!std::isfinite(s) || s < -1e-9 || s > path.length() + 1e-9)
    return R::fail(
        fmt::format("resume point s = {} mm is outside the path [0, {}]", s, path.length()));
  if (!std::isfinite(phi_now)) return R::fail("current heading is not finite");
  s = std::clamp(s, 0.0, path.length());
  const Limits& limits = original.limits();
  const AxisLimits lin = limits.translation(), rot = limits.rotation();
  Trajectory out;
  out.path_ = path;
  out.limits_ = limits;
  out.phi0_ = phi_now;
  auto sp = profile_along(path, lin, s, 0.0);
  if (!sp) return R::fail("cannot resume at s = " + fmt::format("{}", s) + ": " + sp.error());
  out.s_ = std::move(*sp);
  const double dphi = angle_diff(original.goal().phi, phi_now);
  out.t_translation_ = out.s_.duration();
  out.t_rotation_ = rest_to_rest_duration(dphi, rot);
  out.duration_ = std::max(out.t_translation_, out.t_rotation_);
  if (out.t_translation_ > 0.0 && out.t_translation_ < out.duration_)
    out.s_ = out.s_.slowed_by(out.duration_ / out.t_translation_);
  auto h = rest_to_rest_in(dphi, out.duration_, rot);
  if (!h) return R::fail(h.error());
  out.heading_ = std::move(*h);
  out.goal_ = {original.goal().x, original.goal().y, phi_now + dphi};
  return R::ok(std::move(out));
}

}  // namespace mecanum
