#include "trajectory/profile1d.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace mecanum {
namespace {

bool jerk_limited(const AxisLimits& lim) {
  return lim.j > 0.0;
}

/// The boundary of a monotone condition g(x) <= 0 between lo (where it
/// holds) and hi (where it does not; hi may lie on either side of lo): the
/// last x from lo's side where it holds, to ~1e-13 of the interval. Regula
/// falsi with the Illinois correction — superlinear on the smooth distance
/// functions here, where bisection needs ~45 halvings — with a bisection
/// step whenever the interpolated point is not strictly inside.
template <typename G>
double boundary(double lo, double hi, G g) {
  double glo = g(lo), ghi = g(hi);
  if (!(glo <= 0.0)) return lo;
  if (ghi <= 0.0) return hi;
  int last = 0;  // which end moved last (Illinois: halve the other's value when one end sticks)
  for (int it = 0; it < 200 && std::abs(hi - lo) > 1e-13 * std::max(1.0, std::abs(hi)); ++it) {
    double x = (lo * ghi - hi * glo) / (ghi - glo);
    if (!(std::min(lo, hi) < x && x < std::max(lo, hi))) x = 0.5 * (lo + hi);
    const double gx = g(x);
    if (gx <= 0.0) {
      lo = x, glo = gx;
      if (last < 0) ghi *= 0.5;
      last = -1;
      if (gx == 0.0) break;
    } else {
      hi = x, ghi = gx;
      if (last > 0) glo *= 0.5;
      last = 1;
    }
  }
  return lo;
}

/// Appends the fastest ramp from v0 to v1 (either direction) to b.
void append_ramp(MotionProfile::Builder& b, double v0, double v1, const AxisLimits& lim) {
  const double dv = std::abs(v1 - v0), s = v1 >= v0 ? 1.0 : -1.0;
  if (dv <= 0.0) return;
  if (!jerk_limited(lim)) {
    b.phase(dv / lim.a, s * lim.a);
    return;
  }
  const double tj_full = lim.a / lim.j;
  if (dv >= lim.a * tj_full) {  // reaches the acceleration limit: jerk, plateau, jerk
    b.phase(tj_full, 0.0, s * lim.j);
    b.phase(dv / lim.a - tj_full, s * lim.a);
    b.phase(tj_full, s * lim.a, -s * lim.j);
  } else {  // triangular acceleration
    const double tj = std::sqrt(dv / lim.j);
    b.phase(tj, 0.0, s * lim.j);
    b.phase(tj, s * lim.j * tj, -s * lim.j);
  }
}

/// Builds ramp v0 -> vp, cruise at vp, ramp vp -> v1 over `distance`.
MotionProfile build(double sign, double distance, double v0, double vp, double v1,
                    const AxisLimits& lim) {
  MotionProfile::Builder b(sign);
  b.start_velocity(v0);
  append_ramp(b, v0, vp, lim);
  const double cruise = distance - ramp_distance(v0, vp, lim) - ramp_distance(vp, v1, lim);
  if (vp > 0.0) b.cruise(std::max(0.0, cruise) / vp);
  append_ramp(b, vp, v1, lim);
  return b.finish({sign * distance, sign * v1, 0.0});
}

/// Peak speed of the time-optimal rest-to-rest motion over d >= 0 (closed form).
double rest_to_rest_peak(double d, const AxisLimits& lim) {
  if (!jerk_limited(lim)) return std::min(lim.v, std::sqrt(d * lim.a));
  if (2.0 * ramp_distance(0.0, lim.v, lim) <= d) return lim.v;
  const double a = lim.a, j = lim.j;
  // Plateau case: d = vp (vp / a + a / j).
  const double vp = 0.5 * a * (-a / j + std::sqrt(a * a / (j * j) + 4.0 * d / a));
  if (vp >= a * a / j) return vp;
  return std::cbrt(d * d * j / 4.0);  // triangular acceleration: d = 2 vp sqrt(vp / j)
}

/// Cruise speed v <= peak of the rest-to-rest motion over d that lasts T:
/// T(v) = ramp_time(0, v) + d / v, strictly decreasing in v on (0, peak].
double rest_to_rest_speed_for(double d, double T, double peak, const AxisLimits& lim) {
  const double a = lim.a;
  if (!jerk_limited(lim)) {  // v / a + d / v = T, stable root
    const double disc = std::max(0.0, T * T - 4.0 * d / a);
    return std::min(peak, 2.0 * d / (T + std::sqrt(disc)));
  }
  const double j = lim.j, vj = a * a / j;
  if (peak >= vj) {  // try the plateau branch: v / a + a / j + d / v = T
    const double c = T - a / j;
    const double disc = c * c - 4.0 * d / a;
    if (c > 0.0 && disc >= 0.0) {
      const double v = 2.0 * d / (c + std::sqrt(disc));
      if (v >= vj) return std::min(v, peak);
    }
  }
  // Triangular branch: f(v) = 2 sqrt(v / j) + d / v - T on (0, min(peak, vj)].
  double lo = 0.0, hi = std::min(peak, vj);
  double v = hi;
  for (int it = 0; it < 100; ++it) {  // safeguarded Newton, bounded
    const double f = 2.0 * std::sqrt(v / j) + d / v - T;
    if (std::abs(f) <= 1e-13 * T) break;
    if (f > 0.0)
      lo = v;
    else
      hi = v;  // f decreasing: f > 0 means v too small
    const double df = 1.0 / std::sqrt(v * j) - d / (v * v);
    double next = v - f / df;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    v = next;
  }
  return v;
}

}  // namespace

std::string Limits::validate() const {
  auto bad = [](double x) { return !std::isfinite(x) || x <= 0.0; };
  if (bad(v)) return fmt::format("velocity limit must be > 0 mm/s (got {})", v);
  if (bad(a)) return fmt::format("acceleration limit must be > 0 mm/s^2 (got {})", a);
  if (bad(omega)) return fmt::format("angular velocity limit must be > 0 rad/s (got {})", omega);
  if (bad(alpha))
    return fmt::format("angular acceleration limit must be > 0 rad/s^2 (got {})", alpha);
  if (!std::isfinite(jerk) || jerk < 0.0)
    return fmt::format("jerk limit must be >= 0 mm/s^3, 0 = off (got {})", jerk);
  return {};
}

double ramp_time(double v0, double v1, const AxisLimits& lim) {
  const double dv = std::abs(v1 - v0);
  if (!jerk_limited(lim)) return dv / lim.a;
  return dv >= lim.a * lim.a / lim.j ? dv / lim.a + lim.a / lim.j : 2.0 * std::sqrt(dv / lim.j);
}

double ramp_distance(double v0, double v1, const AxisLimits& lim) {
  // The acceleration of a ramp is symmetric in time, so its mean speed is (v0 + v1) / 2.
  return 0.5 * (v0 + v1) * ramp_time(v0, v1, lim);
}

double reachable_speed(double v0, double distance, const AxisLimits& lim) {
  if (ramp_distance(v0, lim.v, lim) <= distance) return lim.v;
  if (!jerk_limited(lim)) return std::sqrt(v0 * v0 + 2.0 * lim.a * distance);
  return boundary(v0, lim.v, [&](double v) { return ramp_distance(v0, v, lim) - distance; });
}

double rest_to_rest_duration(double delta, const AxisLimits& lim) {
  const double d = std::abs(delta);
  if (d == 0.0) return 0.0;
  const double vp = rest_to_rest_peak(d, lim);
  return 2.0 * ramp_time(0.0, vp, lim) + (d - 2.0 * ramp_distance(0.0, vp, lim)) / vp;
}

MotionProfile rest_to_rest(double delta, const AxisLimits& lim) {
  const double d = std::abs(delta);
  if (d == 0.0) return MotionProfile::rest();
  return build(delta < 0 ? -1.0 : 1.0, d, 0.0, rest_to_rest_peak(d, lim), 0.0, lim);
}

Result<MotionProfile> rest_to_rest_in(double delta, double duration, const AxisLimits& lim) {
  using R = Result<MotionProfile>;
  const double d = std::abs(delta);
  if (d == 0.0) return R::ok(MotionProfile::rest(std::max(0.0, duration)));
  const double t_opt = rest_to_rest_duration(d, lim);
  if (!(duration >= t_opt * (1.0 - 1e-12)))
    return R::fail(fmt::format("{} cannot be covered in {} s: the limits need at least {} s", d,
                               duration, t_opt));
  const double peak = rest_to_rest_peak(d, lim);
  const double v = duration <= t_opt ? peak : rest_to_rest_speed_for(d, duration, peak, lim);
  MotionProfile::Builder b(delta < 0 ? -1.0 : 1.0);
  append_ramp(b, 0.0, v, lim);
  // Cruise fills the rest of the duration exactly, so the end time is `duration`.
  b.cruise(duration - 2.0 * ramp_time(0.0, v, lim));
  append_ramp(b, v, 0.0, lim);
  return R::ok(b.finish({delta, 0.0, 0.0}));
}

namespace {

/// Peak speed of time_optimal_profile (v0, v1 already clipped to lim.v).
double time_optimal_peak(double distance, double v0, double v1, const AxisLimits& lim) {
  if (!jerk_limited(lim))
    return std::clamp(std::sqrt(lim.a * distance + 0.5 * (v0 * v0 + v1 * v1)), std::max(v0, v1),
                      lim.v);
  return boundary(std::max(v0, v1), lim.v, [&](double v) {
    return ramp_distance(v0, v, lim) + ramp_distance(v, v1, lim) - distance;
  });
}

}  // namespace

Result<MotionProfile> time_optimal_profile(double distance, double v0, double v1,
                                           const AxisLimits& lim) {
  using R = Result<MotionProfile>;
  const double tol = 1e-9 * std::max(1.0, lim.v);
  if (!(distance >= 0.0) || !std::isfinite(distance))
    return R::fail(fmt::format("distance must be finite and >= 0 (got {})", distance));
  if (!(v0 >= 0.0 && v0 <= lim.v + tol && v1 >= 0.0 && v1 <= lim.v + tol))
    return R::fail(fmt::format("boundary speeds {} and {} must lie in [0, {}]", v0, v1, lim.v));
  v0 = std::min(v0, lim.v);
  v1 = std::min(v1, lim.v);
  const double needed = ramp_distance(v0, v1, lim);
  if (distance < needed - 1e-9 * std::max(1.0, needed))
    return R::fail(
        fmt::format("end speed {} unreachable from {} within {} (the limits need at least {})", v1,
                    v0, distance, needed));
  const double vp = time_optimal_peak(distance, v0, v1, lim);
  if (vp <= 0.0) return R::ok(MotionProfile::rest());
  return R::ok(build(1.0, distance, v0, vp, v1, lim));
}

double time_optimal_duration(double distance, double v0, double v1, const AxisLimits& lim) {
  const double tol = 1e-9 * std::max(1.0, lim.v);
  if (!(distance >= 0.0) || !std::isfinite(distance) || !(v0 >= 0.0 && v0 <= lim.v + tol) ||
      !(v1 >= 0.0 && v1 <= lim.v + tol))
    return std::numeric_limits<double>::infinity();
  v0 = std::min(v0, lim.v);
  v1 = std::min(v1, lim.v);
  const double needed = ramp_distance(v0, v1, lim);
  if (distance < needed - 1e-9 * std::max(1.0, needed))
    return std::numeric_limits<double>::infinity();
  const double vp = time_optimal_peak(distance, v0, v1, lim);
  if (vp <= 0.0) return 0.0;
  // As build(): ramp, cruise over what the ramps leave, ramp.
  const double cruise = distance - ramp_distance(v0, vp, lim) - ramp_distance(vp, v1, lim);
  return ramp_time(v0, vp, lim) + std::max(0.0, cruise) / vp + ramp_time(vp, v1, lim);
}

}  // namespace mecanum

namespace mecanum {
double consistent_acceleration(double v0, double a0, const AxisLimits& lim, bool nonnegative) {
  if (!jerk_limited(lim) || !std::isfinite(a0)) return 0.0;
  double a = std::clamp(a0, -lim.a, lim.a);
  // A ramp of a to zero at the jerk limit changes the speed by a |a| / (2 j).
  const double vmax = std::max(lim.v, std::abs(v0));
  if (a > 0.0) a = std::min(a, std::sqrt(2.0 * lim.j * std::max(0.0, vmax - v0)));
  if (a < 0.0) {
    const double room = nonnegative ? v0 : vmax + v0;
    a = std::max(a, -std::sqrt(2.0 * lim.j * std::max(0.0, room)));
  }
  return a;
}

MotionProfile to_rest(double delta, double v0, double a0, const AxisLimits& lim) {
  MotionProfile::Builder b;
  b.start_velocity(v0);
  const double a = consistent_acceleration(v0, a0, lim, false);
  if (a != 0.0) b.phase(std::abs(a) / lim.j, a, a > 0 ? -lim.j : lim.j);
  double v = b.state().v;
  if (std::abs(v) > lim.v) {  // slightly too fast (rounding, estimates): brake to the limit first
    const double vl = std::copysign(lim.v, v);
    append_ramp(b, v, vl, lim);
    v = vl;
  }
  const double r = delta - b.state().p;
  // Mirror so that the target lies ahead (rm >= 0); vm may then be negative.
  const double sg = (r > 0.0 || (r == 0.0 && v < 0.0)) ? 1.0 : -1.0;
  const double vm = sg * v, rm = sg * r, vl = lim.v;
  // The motion: one ramp vm -> w, a cruise at w, one ramp w -> 0 (w signed, |w| <= v).
  auto covered = [&](double w) { return ramp_distance(vm, w, lim) + ramp_distance(w, 0.0, lim); };
  double w = 0.0, cruise = 0.0;
  if (ramp_distance(vm, 0.0, lim) <= rm) {  // the stopping point is not beyond the target
    if (covered(vl) <= rm) {
      w = vl;
      cruise = (rm - covered(vl)) / vl;
    } else if (!jerk_limited(lim)) {  // (2 w^2 - vm^2) / (2 a) = rm
      w = std::clamp(std::sqrt(0.5 * (2.0 * lim.a * rm + vm * vm)), std::max(vm, 0.0), vl);
    } else {
      w = boundary(std::max(vm, 0.0), vl, [&](double x) { return covered(x) - rm; });
    }
  } else {  // overshoot: come back at w < 0
    if (covered(-vl) >= rm) {
      w = -vl;
      cruise = (covered(-vl) - rm) / vl;
    } else if (!jerk_limited(lim)) {  // (vm^2 - 2 w^2) / (2 a) = rm
      w = -std::min(vl, std::sqrt(std::max(0.0, 0.5 * (vm * vm - 2.0 * lim.a * rm))));
    } else {
      w = boundary(0.0, -vl, [&](double x) { return rm - covered(x); });
    }
  }
  append_ramp(b, v, sg * w, lim);
  b.cruise(cruise);
  append_ramp(b, sg * w, 0.0, lim);
  return b.finish({delta, 0.0, 0.0});
}

BrakeTiming brake_timing(double v0, double a0, const AxisLimits& lim) {
  BrakeTiming b;
  const double vm = v0;
  if (!jerk_limited(lim)) {
    b.A = lim.a;
    b.tp = b.duration = vm / lim.a;
    b.v1 = vm;
    b.s2 = b.stop = 0.5 * vm * b.tp;
    return b;
  }
  const double am = std::clamp(a0, -lim.a, lim.a), j = lim.j;
  if (am < 0.0 && vm < am * am / (2.0 * j)) {
    // Reverses: a to zero (jerk +j), then the reverse speed reached is stopped.
    b.reverses = true;
    const double t0 = -am / j;
    const double s0 = t0 * (vm + t0 * (am / 2 + t0 * j / 6));
    const double back = am * am / (2.0 * j) - vm;
    double A = std::sqrt(j * back), tp = 0.0;
    if (A > lim.a) {
      A = lim.a;
      tp = back / A - A / j;
    }
    b.A = A;
    b.tp = tp;
    b.duration = t0 + 2.0 * A / j + tp;
    b.stop = s0 - 0.5 * back * (2.0 * A / j + tp);  // the ramp's mean speed is back / 2
    return b;
  }
  // Jerk down to -A, (plateau at -A), jerk back to 0 exactly when v reaches 0:
  // vm + am^2 / (2 j) - A^2 / j - A tp = 0.
  double A = std::sqrt(j * vm + 0.5 * am * am), tp = 0.0;
  if (A > lim.a) {
    A = lim.a;
    tp = (vm + am * am / (2.0 * j) - A * A / j) / A;
  }
  const double t1 = (am + A) / j, t3 = A / j;
  b.t1 = t1, b.tp = tp, b.t3 = t3, b.A = A;
  b.s1 = t1 * (vm + t1 * (am / 2 - t1 * j / 6));
  b.v1 = vm + t1 * (am - t1 * j / 2);
  b.s2 = b.s1 + tp * (b.v1 - tp * A / 2);
  const double v2 = b.v1 - A * tp;
  b.stop = b.s2 + t3 * (v2 + t3 * (-A / 2 + t3 * j / 6));
  b.duration = t1 + tp + t3;
  return b;
}

MotionProfile brake(double v0, double a0, const AxisLimits& lim) {
  const double sg = (v0 > 0.0 || (v0 == 0.0 && a0 >= 0.0)) ? 1.0 : -1.0;
  MotionProfile::Builder b(sg);
  b.start_velocity(sg * v0);
  const BrakeTiming t = brake_timing(sg * v0, sg * a0, lim);
  if (!jerk_limited(lim)) {
    b.phase(t.tp, -lim.a);
    return b.finish({b.state().p, 0.0, 0.0});
  }
  const double am = std::clamp(sg * a0, -lim.a, lim.a), j = lim.j;
  if (t.reverses) {
    // Decelerating too hard to reach zero acceleration before the velocity
    // crosses zero (a profile passing through zero speed): bring the
    // acceleration to zero, which reverses a little, then stop that.
    b.phase(-am / j, am, j);
    b.phase(t.A / j, 0.0, j);
    b.phase(t.tp, t.A);
    b.phase(t.A / j, t.A, -j);
    return b.finish({b.state().p, 0.0, 0.0});
  }
  b.phase(t.t1, am, -j);
  b.phase(t.tp, -t.A);
  b.phase(t.t3, -t.A, j);
  return b.finish({b.state().p, 0.0, 0.0});
}

}  // namespace mecanum
