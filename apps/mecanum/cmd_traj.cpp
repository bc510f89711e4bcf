// mecanum traj: sample a synchronous trajectory (point-to-point or through via
// points), from rest or from a moving state (--from-velocity).
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "commands.hpp"
#include "report/plot.hpp"
#include "trajectory/trajectory.hpp"

namespace mecanum::cli {
namespace {

struct TrajOptions {
  std::string from, to, format = "csv", plot, from_velocity, from_acceleration;
  std::vector<std::string> via;
  Limits limits;
  double blend = 100.0, blend_tol = 0.0, dt = 0.01;
};

constexpr double kMaxSamples = 2e7;  // bounds the output of a tiny --dt

std::vector<double> sample_times(double duration, double dt) {
  const auto n = static_cast<std::size_t>(std::floor(duration / dt + 1e-9));
  std::vector<double> ts;
  ts.reserve(n + 2);
  for (std::size_t k = 0; k <= n; ++k) ts.push_back(static_cast<double>(k) * dt);
  if (ts.back() < duration - 1e-12) ts.push_back(duration);  // t = T is always included
  return ts;
}

plot::Chart path_chart(const Trajectory& tr, const TrajectoryRequest& req) {
  plot::Chart c{"Path (world frame)", "x [mm]", "y [mm]"};
  c.equal_aspect = true;
  plot::Series path{"trajectory"}, pts{"via points"};
  for (int k = 0; k <= 1000; ++k) {
    const auto s = tr.at(tr.duration() * k / 1000);
    path.x.push_back(s.pose.x), path.y.push_back(s.pose.y);
  }
  pts.color = plot::palette(1), pts.markers = true, pts.dashed = true, pts.width = 1;
  pts.x.push_back(req.from.x), pts.y.push_back(req.from.y);
  for (const auto& v : req.via) pts.x.push_back(v.x), pts.y.push_back(v.y);
  pts.x.push_back(req.to.x), pts.y.push_back(req.to.y);
  c.series = {pts, path};
  return c;
}

int run_traj(const TrajOptions& o) {
  TrajectoryRequest req;
  req.from = parse_pose(o.from, "--from");
  req.to = parse_pose(o.to, "--to");
  for (const auto& v : o.via) req.via.push_back(parse_point(v, "--via"));
  req.limits = o.limits;
  // World-frame start velocity / acceleration, parsed like a pose (X,Y,PHI ->
  // VX,VY,OMEGA), so malformed and non-finite values get the same messages.
  if (!o.from_velocity.empty()) {
    const Pose2 v = parse_pose(o.from_velocity, "--from-velocity");
    req.initial_velocity = {v.x, v.y, v.phi};
  }
  if (!o.from_acceleration.empty()) {
    if (o.from_velocity.empty())
      throw UsageError("--from-acceleration needs --from-velocity (the state it belongs to)");
    const Pose2 a = parse_pose(o.from_acceleration, "--from-acceleration");
    req.initial_acceleration = {a.x, a.y, a.phi};
  }
  req.blend_radius = o.blend;
  req.blend_tolerance = o.blend_tol;
  require_positive(o.blend_tol, "--blend-tol", true);
  require_positive(o.dt, "--dt");
  require_positive(o.blend, "--blend", true);
  if (const auto e = req.limits.validate(); !e.empty()) throw UsageError(e);
  // The planner accepts up to 1 % above the limits (braked down); name the flag beyond.
  if (const double v = req.initial_velocity.linear().norm(); v > req.limits.v * 1.01)
    throw UsageError(
        fmt::format("--from-velocity: speed {} mm/s is above --vmax {} mm/s", v, req.limits.v));
  if (const double w = std::abs(req.initial_velocity.omega); w > req.limits.omega * 1.01)
    throw UsageError(fmt::format("--from-velocity: turn rate {} rad/s is above --wmax {} rad/s", w,
                                 req.limits.omega));
  const auto tr = plan_trajectory(req);
  if (!tr) throw UsageError(tr.error());
  if (tr->duration() / o.dt > kMaxSamples)
    throw UsageError(fmt::format("--dt {} gives more than {:.0f} samples for {:.3f} s", o.dt,
                                 kMaxSamples, tr->duration()));
  const auto times = sample_times(tr->duration(), o.dt);
  std::string out;
  if (o.format == "csv") {
    out = "t,x,y,phi,vx,vy,omega\n";
    for (double t : times) {
      const auto s = tr->at(t);
      out += fmt::format("{:.6f},{:.6f},{:.6f},{:.9f},{:.6f},{:.6f},{:.9f}\n", t, s.pose.x,
                         s.pose.y, s.pose.phi, s.velocity.vx, s.velocity.vy, s.velocity.omega);
    }
  } else {
    nlohmann::json samples = nlohmann::json::array();
    for (double t : times) {
      const auto s = tr->at(t);
      samples.push_back({{"t", t},
                         {"x", s.pose.x},
                         {"y", s.pose.y},
                         {"phi", s.pose.phi},
                         {"vx", s.velocity.vx},
                         {"vy", s.velocity.vy},
                         {"omega", s.velocity.omega}});
    }
    out = nlohmann::json{{"duration", tr->duration()}, {"samples", samples}}.dump() + "\n";
  }
  std::fwrite(out.data(), 1, out.size(), stdout);
  if (!o.plot.empty()) {
    plot::Chart speed{"Velocity", "t [s]", "mm/s"}, turn{"Heading", "t [s]", "rad, rad/s"};
    plot::Series vx{"vx"}, vy{"vy"}, v{"|v|"}, phi{"phi"}, om{"omega"};
    vy.color = plot::palette(1), v.color = plot::palette(6), v.dashed = true;
    om.color = plot::palette(1);
    for (int k = 0; k <= 1000; ++k) {
      const double t = tr->duration() * k / 1000;
      const auto s = tr->at(t);
      for (auto* ser : {&vx, &vy, &v, &phi, &om}) ser->x.push_back(t);
      vx.y.push_back(s.velocity.vx), vy.y.push_back(s.velocity.vy);
      v.y.push_back(s.velocity.linear().norm());
      phi.y.push_back(s.pose.phi), om.y.push_back(s.velocity.omega);
    }
    speed.series = {vx, vy, v};
    turn.series = {phi, om};
    if (auto r = plot::save(o.plot, {path_chart(*tr, req), speed, turn}, 3, 520, 420); !r)
      throw UsageError(r.error());
    std::fprintf(stderr, "plot written to %s\n", o.plot.c_str());
  }
  return 0;
}

}  // namespace

Command add_traj(CLI::App& parent) {
  auto o = std::make_shared<TrajOptions>();
  auto* app = parent.add_subcommand("traj", "Sample a time-optimal synchronous trajectory");
  app->add_option("--from", o->from, "start pose X,Y,PHI (mm, mm, rad)")->required();
  app->add_option("--to", o->to, "goal pose X,Y,PHI (mm, mm, rad)")->required();
  app->add_option("--via", o->via, "via point X,Y (repeatable; heading is free there)");
  app->add_option("--from-velocity", o->from_velocity,
                  "start moving: world-frame velocity VX,VY,OMEGA (mm/s, mm/s, rad/s)");
  app->add_option("--from-acceleration", o->from_acceleration,
                  "with --from-velocity: world-frame acceleration AX,AY,ALPHA (mm/s^2, rad/s^2; "
                  "its tangential part is matched with --jmax > 0)");
  app->add_option("--vmax", o->limits.v, "path speed limit, mm/s")->capture_default_str();
  app->add_option("--amax", o->limits.a, "acceleration limit (incl. centripetal), mm/s^2")
      ->capture_default_str();
  app->add_option("--wmax", o->limits.omega, "turn rate limit, rad/s")->capture_default_str();
  app->add_option("--alphamax", o->limits.alpha, "angular acceleration limit, rad/s^2")
      ->capture_default_str();
  app->add_option("--jmax", o->limits.jerk,
                  fmt::format("jerk limit, mm/s^3; 0 = trapezoidal, e.g. {} for a smooth S-curve",
                              Limits::kDefaultJerk))
      ->capture_default_str();
  app->add_option("--blend", o->blend, "blend radius at via points, mm (0 = stop at each)")
      ->capture_default_str();
  app->add_option("--blend-tol", o->blend_tol,
                  "max. distance of a blend from its corner, mm (0 = off)")
      ->capture_default_str();
  app->add_option("--dt", o->dt, "sample period, s")->capture_default_str();
  app->add_option("--format", o->format, "output format")
      ->check(CLI::IsMember({"csv", "json"}))
      ->capture_default_str();
  app->add_option("--plot", o->plot, "also draw path and profiles to FILE (.svg or .png)");
  return {app, [o] { return run_traj(*o); }};
}

}  // namespace mecanum::cli
