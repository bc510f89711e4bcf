#include "report/run_report.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/angle.hpp"
#include "report/scene_chart.hpp"

namespace mecanum {

RunMetrics evaluate_run(const std::vector<LogSample>& log, const Trajectory& traj,
                        const Pose2& goal, const ConfigurationSpace& space, double pos_tol,
                        double head_tol) {
  RunMetrics m;
  m.planned_duration_s = traj.duration();
  if (log.empty()) return m;
  double sum_sq = 0;
  m.min_clearance_mm = std::numeric_limits<double>::infinity();
  for (const LogSample& s : log) {
    const Pose2& p = std::isfinite(s.truth.x) ? s.truth : s.estimate;
    const double e = (p.position() - s.reference.position()).norm();
    sum_sq += e * e;
    m.max_tracking_error_mm = std::max(m.max_tracking_error_mm, e);
    m.min_clearance_mm = std::min(m.min_clearance_mm, space.clearance(p.position()));
  }
  m.rms_tracking_error_mm = std::sqrt(sum_sq / static_cast<double>(log.size()));
  const LogSample& last = log.back();
  const Pose2& p = std::isfinite(last.truth.x) ? last.truth : last.estimate;
  m.final_position_error_mm = (p.position() - goal.position()).norm();
  m.final_heading_error_rad = std::abs(angle_diff(p.phi, goal.phi));
  m.reached = m.final_position_error_mm <= pos_tol && m.final_heading_error_rad <= head_tol;
  m.duration_s = last.t - log.front().t;
  if (log.size() > 1) {
    const double dt_mean = m.duration_s / static_cast<double>(log.size() - 1);
    double var = 0;
    for (std::size_t i = 1; i < log.size(); ++i) {
      const double d = (log[i].t - log[i - 1].t) - dt_mean;
      var += d * d;
    }
    m.loop_rate_hz = dt_mean > 0 ? 1.0 / dt_mean : 0;
    m.loop_jitter_ms = 1e3 * std::sqrt(var / static_cast<double>(log.size() - 1));
  }
  return m;
}

namespace {

nlohmann::json to_json(const RunMetrics& m) {
  return {{"reached", m.reached},
          {"stop_reason", m.stop_reason},
          {"final_position_error_mm", m.final_position_error_mm},
          {"final_heading_error_rad", m.final_heading_error_rad},
          {"rms_tracking_error_mm", m.rms_tracking_error_mm},
          {"max_tracking_error_mm", m.max_tracking_error_mm},
          {"min_clearance_mm", m.min_clearance_mm},
          {"duration_s", m.duration_s},
          {"planned_duration_s", m.planned_duration_s},
          {"loop_rate_hz", m.loop_rate_hz},
          {"loop_jitter_ms", m.loop_jitter_ms},
          {"tracker_dropouts", m.tracker_dropouts},
          {"tracker_outliers", m.tracker_outliers}};
}

std::string num(double v) {
  return std::isfinite(v) ? fmt::format("{:.4f}", v) : "";
}

}  // namespace

Result<bool> write_run_report(const std::string& dir, const Scene& scene,
                              const ConfigurationSpace& space, const std::vector<Vec2>& planned,
                              const Trajectory& traj, const std::vector<LogSample>& log,
                              const RunMetrics& m) {
  using R = Result<bool>;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return R::fail(fmt::format("cannot create report directory '{}': {}", dir, ec.message()));
  {
    std::ofstream f(dir + "/metrics.json");
    f << to_json(m).dump(2) << "\n";
    if (!f) return R::fail("cannot write " + dir + "/metrics.json");
  }
  {
    std::ofstream f(dir + "/log.csv");
    f << "t,x_true,y_true,phi_true,x_est,y_est,phi_est,x_ref,y_ref,phi_ref,vx_cmd,vy_cmd,omega_"
         "cmd\n";
    for (const auto& s : log) {
      f << fmt::format("{:.4f},{},{},{},{},{},{},{},{},{},{},{},{}\n", s.t, num(s.truth.x),
                       num(s.truth.y), num(s.truth.phi), num(s.estimate.x), num(s.estimate.y),
                       num(s.estimate.phi), num(s.reference.x), num(s.reference.y),
                       num(s.reference.phi), num(s.command.vx), num(s.command.vy),
                       num(s.command.omega));
    }
    if (!f) return R::fail("cannot write " + dir + "/log.csv");
  }
  // Plan view: planned path (polyline), trajectory (blended), driven path.
  plot::Chart view =
      plot::scene_chart(scene, space, fmt::format("{}: planned and driven path", scene.name));
  std::vector<Vec2> ref, driven;
  for (int k = 0; k <= 2000; ++k)
    ref.push_back(traj.at(traj.duration() * k / 2000).pose.position());
  for (const auto& s : log)
    driven.push_back((std::isfinite(s.truth.x) ? s.truth : s.estimate).position());
  auto planned_series = plot::polyline("planned path", planned, plot::palette(5), 1.2);
  planned_series.dashed = true;
  view.series.push_back(planned_series);
  view.series.push_back(plot::polyline("reference", ref, plot::palette(0), 2.0));
  view.series.push_back(plot::polyline("driven", driven, plot::palette(1), 1.2));
  for (const char* ext : {".svg", ".png"})
    if (auto r = plot::save(dir + "/plan" + ext, {view}, 1, 900, 700); !r) return r;

  plot::Chart pose("Pose", "t [s]", "mm"),
      vel("Command (vehicle frame)", "t [s]", "mm/s, rad/s x 100"),
      err("Tracking error", "t [s]", "mm");
  plot::Series x("x", plot::palette(0)), y("y", plot::palette(1)), xr("x ref", plot::palette(0)),
      yr("y ref", plot::palette(1)), vx("vx", plot::palette(0)), vy("vy", plot::palette(1)),
      w("omega x 100", plot::palette(2)), e("|p - p_ref|", plot::palette(3));
  xr.dashed = yr.dashed = true;
  for (const auto& s : log) {
    const Pose2& p = std::isfinite(s.truth.x) ? s.truth : s.estimate;
    for (auto* ser : {&x, &y, &xr, &yr, &vx, &vy, &w, &e}) ser->x.push_back(s.t);
    x.y.push_back(p.x), y.y.push_back(p.y), xr.y.push_back(s.reference.x),
        yr.y.push_back(s.reference.y);
    vx.y.push_back(s.command.vx), vy.y.push_back(s.command.vy),
        w.y.push_back(100 * s.command.omega);
    e.y.push_back((p.position() - s.reference.position()).norm());
  }
  pose.series = {xr, yr, x, y};
  vel.series = {vx, vy, w};
  err.series = {e};
  for (const char* ext : {".svg", ".png"})
    if (auto r = plot::save(dir + "/run" + ext, {pose, vel, err}, 1, 900, 300); !r) return r;
  return R::ok(true);
}

}  // namespace mecanum
