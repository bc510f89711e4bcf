#include "trajectory/path_speed.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/units.hpp"
#include "trajectory/profile1d.hpp"

namespace mecanum {
namespace {

/// One piece of the speed problem: a line, or a slice of a blend arc.
struct Piece {
  enum class Kind {
    kLine,      ///< free 1-D profile
    kSlice,     ///< arc slice: constant tangential acceleration within the friction circle
    kConstant,  ///< curved element in jerk-limited mode: constant speed
  };
  Kind kind;
  double length;
  double kappa;  ///< |curvature| (arc slices)
  double cap;    ///< speed limit on the piece
  bool stop_before;
};

/// Arcs are cut into slices of at most this angle; within a slice the
/// tangential acceleration is constant and chosen so that tangential and
/// centripetal acceleration together stay within a (a discretised friction
/// circle; 32 slices per half turn keep the time within 1 % of the continuum).
constexpr double kArcSlice = kPi / 32;

/// Highest speed at the far end of an arc slice entered at v0, with constant
/// tangential acceleration (v^2 - v0^2) / (2 ds) and centripetal kappa v^2
/// whose vector sum stays <= a at the (faster) far end. Closed form: the
/// larger root of a quadratic in x = v^2.
double slice_reachable(double v0, const Piece& p, double a) {
  const double x0 = v0 * v0, ds = p.length;
  const double q = 1.0 / (4.0 * ds * ds);
  const double A = q + p.kappa * p.kappa, B = -2.0 * q * x0, C = q * x0 * x0 - a * a;
  const double disc = std::max(0.0, B * B - 4.0 * A * C);
  return std::sqrt(std::max(x0, (-B + std::sqrt(disc)) / (2.0 * A)));
}

}  // namespace

double element_speed_cap(const PathElement& e, const AxisLimits& lim) {
  const double cap = std::min(lim.v, e.speed_cap);
  switch (e.kind) {
    case PathElement::Kind::kLine:
      return cap;
    case PathElement::Kind::kArc:
      // Centripetal a / R; with jerk the arc is run at constant speed, whose
      // jerk vector is -kappa^2 v^3 t: |jerk| = v^3 / R^2 <= j.
      if (lim.j > 0.0)
        return std::min(
            {cap, std::sqrt(lim.a * e.radius), std::cbrt(lim.j) * std::pow(e.radius, 2.0 / 3.0)});
      return std::min(cap, std::sqrt(lim.a * e.radius));
    case PathElement::Kind::kClothoid: {
      // At constant speed v the acceleration is kappa v^2 (<= a) and the jerk
      // vector is v^3 (kappa' n - kappa^2 t), |jerk| = v^3 sqrt(kappa'^2 + kappa^4) <= j.
      const double k = e.max_curvature(), c = e.kappa_rate;
      if (lim.j <= 0.0) return std::min(cap, std::sqrt(lim.a / k));
      return std::min(
          {cap, std::sqrt(lim.a / k), std::cbrt(lim.j / std::sqrt(c * c + k * k * k * k))});
    }
  }
  return cap;
}

/// Junction speeds from a forward and a backward pass (each junction gets the
/// highest speed from which every neighbour is still feasible — the standard
/// time-optimal scheme for a chain of segments with speed caps).
Result<MotionProfile> profile_along(const Path& path, const AxisLimits& lim, double s_start,
                                    double v_start) {
  using R = Result<MotionProfile>;
  const bool jerk = lim.j > 0.0;
  std::vector<Piece> pieces;
  pieces.reserve(path.elements().size() + 8);
  for (std::size_t i = 0; i < path.elements().size(); ++i) {
    const PathElement& e = path.elements()[i];
    const double end = e.s0 + e.length;
    // A start within rounding of an element's end (a stop at a cusp) starts
    // on the next element.
    if (end <= s_start + 1e-9) continue;
    const bool whole = e.s0 >= s_start;
    const double len = whole ? e.length : end - s_start;
    const double cap = element_speed_cap(e, lim);
    const bool stop = whole && path.stops_before(i) && !pieces.empty();
    if (e.kind == PathElement::Kind::kLine) {
      pieces.push_back({Piece::Kind::kLine, len, 0.0, cap, stop});
    } else if (!jerk) {
      // Trapezoidal: curves (arcs, the clothoid of a braking lead-in) in
      // slices; a clothoid slice uses its largest curvature (at one end).
      const double kmax = e.max_curvature();
      // A cut-off first curve gets two slices at least: started at rest, one
      // slice of constant tangential acceleration could not also end at rest.
      const int slices =
          std::max(whole ? 1 : 2, static_cast<int>(std::ceil(len * kmax / kArcSlice)));
      const double ds = len / slices, first = e.length - len;
      for (int k = 0; k < slices; ++k) {
        const double kappa = e.kind == PathElement::Kind::kArc
                                 ? 1.0 / e.radius
                                 : std::max(std::abs(e.curvature_at(first + k * ds)),
                                            std::abs(e.curvature_at(first + (k + 1) * ds)));
        pieces.push_back({Piece::Kind::kSlice, ds, kappa, cap, stop && k == 0});
      }
    } else {
      pieces.push_back({Piece::Kind::kConstant, len, e.max_curvature(), cap, stop});
    }
  }
  const std::size_t n = pieces.size();
  if (n == 0) {
    if (v_start > 0.0) return R::fail("no path left to brake on");
    MotionProfile::Builder b(1.0, {s_start, 0.0, 0.0});
    return R::ok(b.finish({std::max(s_start, path.length()), 0.0, 0.0}));
  }
  std::vector<double> junction(n + 1, 0.0);  // speed where piece i starts; [n] = end
  junction[0] = v_start;
  for (std::size_t i = 1; i < n; ++i)
    junction[i] = pieces[i].stop_before ? 0.0 : std::min(pieces[i - 1].cap, pieces[i].cap);
  auto reach = [&](double v0, const Piece& p) {
    switch (p.kind) {
      case Piece::Kind::kSlice:
        return slice_reachable(v0, p, lim.a);
      case Piece::Kind::kConstant:
        return v0;
      case Piece::Kind::kLine:
        break;
    }
    return reachable_speed(v0, p.length, {p.cap, lim.a, lim.j});
  };
  for (std::size_t i = 0; i < n; ++i)
    junction[i + 1] = std::min(junction[i + 1], reach(junction[i], pieces[i]));
  for (std::size_t i = n; i-- > 0;)
    junction[i] = std::min(junction[i], reach(junction[i + 1], pieces[i]));
  if (junction[0] < v_start * (1.0 - 1e-9) - 1e-12)
    return R::fail("the start speed cannot be held within the limits ahead");
  junction[0] = v_start;
  if (pieces[0].kind != Piece::Kind::kLine && v_start > pieces[0].cap * (1.0 + 1e-9))
    return R::fail("the start speed is above what the curve allows");

  MotionProfile::Builder b(1.0, {s_start, 0.0, 0.0});
  b.start_velocity(v_start);
  for (std::size_t i = 0; i < n; ++i) {
    const double v0 = junction[i], v1 = junction[i + 1];
    if (pieces[i].kind != Piece::Kind::kLine) {
      if (!(v0 + v1 > 0.0))
        return R::fail("a curve cannot be started at rest in jerk-limited mode");
      b.phase(2.0 * pieces[i].length / (v0 + v1), (v1 * v1 - v0 * v0) / (2.0 * pieces[i].length));
      continue;
    }
    auto seg = time_optimal_profile(pieces[i].length, v0, v1, {pieces[i].cap, lim.a, lim.j});
    if (!seg) return R::fail("internal: infeasible line after the speed pass: " + seg.error());
    b.append(*seg);
  }
  return R::ok(b.finish({path.length(), 0.0, 0.0}));
}

}  // namespace mecanum
