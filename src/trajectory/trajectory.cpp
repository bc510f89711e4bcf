#include "trajectory/trajectory.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/angle.hpp"
#include "trajectory/profile1d.hpp"

namespace mecanum {
namespace {

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.phi);
}

/// One piece of the speed problem: a line, or a slice of a blend arc.
struct Piece {
  enum class Kind {
    kLine,      ///< free 1-D profile
    kSlice,     ///< arc slice: constant tangential acceleration within the friction circle
    kConstant,  ///< clothoid blend: constant speed (jerk-limited mode)
  };
  Kind kind;
  double length;
  double kappa;  ///< |curvature| (arc slices)
  double cap;    ///< speed limit on the piece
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

/// Arc length over time for a path of lines and blend arcs: time-optimal 1-D
/// profiles on the lines, constant tangential acceleration on each arc slice,
/// junction speeds from a forward and a backward pass (each junction gets the
/// highest speed from which every neighbour is still feasible — the standard
/// time-optimal scheme for a chain of segments with speed caps).
Result<MotionProfile> profile_along(const Path& path, const AxisLimits& lim) {
  using R = Result<MotionProfile>;
  std::vector<Piece> pieces;
  std::vector<bool> stop_before;  // the path must be at rest where piece i starts
  for (std::size_t i = 0; i < path.elements().size(); ++i) {
    const PathElement& e = path.elements()[i];
    switch (e.kind) {
      case PathElement::Kind::kLine:
        pieces.push_back({Piece::Kind::kLine, e.length, 0.0, lim.v});
        stop_before.push_back(path.stops_before(i));
        break;
      case PathElement::Kind::kArc: {
        const double cap = std::min(lim.v, std::sqrt(lim.a * e.radius));  // centripetal <= a
        const int slices =
            std::max(1, static_cast<int>(std::ceil(e.length / e.radius / kArcSlice)));
        for (int k = 0; k < slices; ++k) {
          pieces.push_back({Piece::Kind::kSlice, e.length / slices, 1.0 / e.radius, cap});
          stop_before.push_back(false);
        }
        break;
      }
      case PathElement::Kind::kClothoid: {
        // At constant speed v the acceleration is kappa v^2 (<= a) and the jerk
        // vector is v^3 (kappa' n - kappa^2 t), |jerk| = v^3 sqrt(kappa'^2 + kappa^4) <= j.
        const double k = e.max_curvature(), c = e.kappa_rate;
        const double cap = std::min(
            {lim.v, std::sqrt(lim.a / k), std::cbrt(lim.j / std::sqrt(c * c + k * k * k * k))});
        pieces.push_back({Piece::Kind::kConstant, e.length, k, cap});
        stop_before.push_back(false);
        break;
      }
    }
  }
  const std::size_t n = pieces.size();
  std::vector<double> junction(n + 1, 0.0);  // speed where piece i starts; [n] = end
  for (std::size_t i = 1; i < n; ++i) {
    junction[i] = stop_before[i] ? 0.0 : std::min(pieces[i - 1].cap, pieces[i].cap);
  }
  auto reach = [&](double v0, const Piece& p) {
    switch (p.kind) {
      case Piece::Kind::kSlice:
        return slice_reachable(v0, p, lim.a);
      case Piece::Kind::kConstant:
        return v0;
      case Piece::Kind::kLine:
        break;
    }
    return reachable_speed(v0, p.length, lim);
  };
  for (std::size_t i = 0; i < n; ++i)
    junction[i + 1] = std::min(junction[i + 1], reach(junction[i], pieces[i]));
  for (std::size_t i = n; i-- > 0;)
    junction[i] = std::min(junction[i], reach(junction[i + 1], pieces[i]));

  MotionProfile::Builder b;
  for (std::size_t i = 0; i < n; ++i) {
    const double v0 = junction[i], v1 = junction[i + 1];
    if (pieces[i].kind != Piece::Kind::kLine) {
      if (!(v0 + v1 > 0.0)) return R::fail("internal: blend at zero speed");
      b.phase(2.0 * pieces[i].length / (v0 + v1), (v1 * v1 - v0 * v0) / (2.0 * pieces[i].length));
      continue;
    }
    auto seg = time_optimal_profile(pieces[i].length, v0, v1, lim);
    if (!seg) return R::fail("internal: infeasible line after the speed pass: " + seg.error());
    b.append(*seg);
  }
  return R::ok(b.finish({path.length(), 0.0, 0.0}));
}

}  // namespace

Result<Trajectory> plan_trajectory(const TrajectoryRequest& req) {
  using R = Result<Trajectory>;
  if (const std::string e = req.limits.validate(); !e.empty()) return R::fail(e);
  if (!finite(req.from)) return R::fail("start pose is not finite");
  if (!finite(req.to)) return R::fail("goal pose is not finite");

  const BlendShape shape = req.limits.jerk > 0.0 ? BlendShape::kClothoid : BlendShape::kArc;
  std::vector<Vec2> points;
  if (!req.via.empty()) {
    points.reserve(req.via.size() + 2);
    points.push_back(req.from.position());
    points.insert(points.end(), req.via.begin(), req.via.end());
    points.push_back(req.to.position());
  }
  const Vec2 ends[2] = {req.from.position(), req.to.position()};
  auto path = req.via.empty() ? Path::through(ends, req.blend_radius, shape, req.blend_tolerance)
                              : Path::through(points, req.blend_radius, shape, req.blend_tolerance);
  if (!path) return R::fail(path.error());

  Trajectory traj;
  traj.path_ = std::move(*path);
  traj.phi0_ = req.from.phi;
  const AxisLimits lin = req.limits.translation(), rot = req.limits.rotation();
  const double dphi = angle_diff(req.to.phi, req.from.phi);
  const double length = traj.path_.length();
  const bool straight = traj.path_.elements().size() <= 1;

  if (straight) {
    traj.t_translation_ = rest_to_rest_duration(length, lin);
  } else {
    auto s = profile_along(traj.path_, lin);
    if (!s) return R::fail(s.error());
    traj.s_ = std::move(*s);
    traj.t_translation_ = traj.s_.duration();
  }
  traj.t_rotation_ = rest_to_rest_duration(dphi, rot);
  traj.duration_ = std::max(traj.t_translation_, traj.t_rotation_);

  if (straight) {
    auto s = rest_to_rest_in(length, traj.duration_, lin);
    if (!s) return R::fail(s.error());
    traj.s_ = std::move(*s);
  } else if (traj.t_translation_ < traj.duration_) {
    // Rotation is the bottleneck: run the whole path uniformly slower.
    traj.s_ = traj.s_.slowed_by(traj.duration_ / traj.t_translation_);
  }
  auto h = rest_to_rest_in(dphi, traj.duration_, rot);
  if (!h) return R::fail(h.error());
  traj.heading_ = std::move(*h);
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
  const PathElement& e = el[el.size() == 1 ? 0 : path_.element_at(s.p)];
  const double ds = std::clamp(s.p - e.s0, 0.0, e.length);
  // The exact goal at the end of the path (no rounding from start + dir * length).
  const Vec2 p = s.p >= path_.length() ? path_.end() : e.point_at(ds);
  Vec2 v, a;
  if (e.kind == PathElement::Kind::kLine) {
    v = e.dir * s.v;
    a = e.dir * s.a;
  } else {
    const Vec2 u = e.tangent_at(ds);
    v = u * s.v;
    a = u * s.a + Vec2{-u.y, u.x} * (e.curvature_at(ds) * s.v * s.v);  // + centripetal
  }
  out.pose.x = p.x;
  out.pose.y = p.y;
  out.velocity.vx = v.x;
  out.velocity.vy = v.y;
  out.acceleration.vx = a.x;
  out.acceleration.vy = a.y;
  return out;
}

}  // namespace mecanum
