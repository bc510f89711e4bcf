#include "service/session_report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/angle.hpp"
#include "planning/cspace.hpp"
#include "report/plot.hpp"
#include "report/scene_chart.hpp"

namespace mecanum::service {
namespace {

const Pose2& best_pose(const SessionSample& s) {
  return s.truth ? *s.truth : s.tick.estimate;
}

bool moving(Mode m) {
  return m == Mode::kMoving || m == Mode::kPaused || m == Mode::kStopping;
}

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string csv(double v) {
  return std::isfinite(v) ? fmt::format("{:.4f}", v) : "";
}

}  // namespace

SessionMetrics evaluate_session(const Scene& scene, const std::vector<SessionSample>& log,
                                const std::vector<MissionInfo>& missions) {
  SessionMetrics m;
  m.scene = scene.name;
  m.ticks = static_cast<long>(log.size());
  if (!log.empty()) m.duration_s = log.back().tick.t - log.front().tick.t;
  if (log.size() > 1) {
    const double mean = m.duration_s / static_cast<double>(log.size() - 1);
    double var = 0;
    for (std::size_t i = 1; i < log.size(); ++i) {
      const double d = (log[i].tick.t - log[i - 1].tick.t) - mean;
      var += d * d;
    }
    m.loop_rate_hz = mean > 0 ? 1.0 / mean : 0;
    m.loop_jitter_ms = 1e3 * std::sqrt(var / static_cast<double>(log.size() - 1));
  }
  const ConfigurationSpace outline = ConfigurationSpace::vehicle_outline(scene);
  double sum_sq = 0;
  long n = 0;
  m.min_clearance_mm = std::numeric_limits<double>::infinity();
  for (const SessionSample& s : log) {
    if (!s.tick.have_pose && !s.truth) continue;
    const Pose2& p = best_pose(s);
    m.min_clearance_mm = std::min(m.min_clearance_mm, outline.clearance(p.position()));
    if (!moving(s.tick.mode)) continue;
    const double e = (p.position() - s.tick.reference.position()).norm();
    sum_sq += e * e;
    ++n;
    m.max_tracking_error_mm = std::max(m.max_tracking_error_mm, e);
  }
  if (n > 0) m.rms_tracking_error_mm = std::sqrt(sum_sq / static_cast<double>(n));
  m.dynamic_min_clearance_mm = std::numeric_limits<double>::infinity();
  m.dynamic_min_clearance_moving_mm = std::numeric_limits<double>::infinity();
  const SessionSample* before = nullptr;  // the previous sample with a true pose
  for (const SessionSample& s : log) {
    if (!s.truth || scene.dynamic_obstacles.empty()) continue;
    const double d =
        dynamic_obstacle_distance(scene.dynamic_obstacles, s.truth->position(), s.tick.t) -
        scene.vehicle_radius;
    m.dynamic_min_clearance_mm = std::min(m.dynamic_min_clearance_mm, d);
    const double dt = before ? s.tick.t - before->tick.t : 0.0;
    if (dt > 0 && (s.truth->position() - before->truth->position()).norm() > kMovingSpeed * dt)
      m.dynamic_min_clearance_moving_mm = std::min(m.dynamic_min_clearance_moving_mm, d);
    before = &s;
  }
  if (!std::isfinite(m.dynamic_min_clearance_mm)) m.dynamic_min_clearance_mm = NAN;
  if (!std::isfinite(m.dynamic_min_clearance_moving_mm)) m.dynamic_min_clearance_moving_mm = NAN;
  if (!log.empty()) {
    const TickRecord& last = log.back().tick;
    m.protective_stops = last.protective_stops;
    m.slowdowns = last.slowdowns;
    m.replans = last.obstacle_replans;
    m.time_lost_s = last.blocked_s;
  }
  if (!std::isfinite(m.min_clearance_mm)) m.min_clearance_mm = NAN;
  m.contact = std::isfinite(m.min_clearance_mm) && m.min_clearance_mm <= 0;
  for (const MissionInfo& mi : missions) {
    MissionMetrics mm;
    mm.mission = mi;
    double sq = 0;
    long k = 0;
    const SessionSample* last = nullptr;
    for (const SessionSample& s : log) {
      if (s.tick.t < mi.started_t || s.tick.t > mi.ended_t) continue;
      last = &s;
      if (s.tick.mission != mi.id || !moving(s.tick.mode)) continue;
      const double e = (best_pose(s).position() - s.tick.reference.position()).norm();
      sq += e * e;
      ++k;
      mm.max_tracking_error_mm = std::max(mm.max_tracking_error_mm, e);
    }
    if (k > 0) mm.rms_tracking_error_mm = std::sqrt(sq / static_cast<double>(k));
    if (last && last->truth) {
      mm.true_final_position_error_mm = (last->truth->position() - mi.goal.position()).norm();
      mm.true_final_heading_error_rad = std::abs(angle_diff(last->truth->phi, mi.goal.phi));
    }
    m.reached += mi.status == MissionStatus::kReached;
    m.failed += mi.status == MissionStatus::kFailed;
    m.cancelled += mi.status == MissionStatus::kCancelled;
    m.missions.push_back(mm);
  }
  return m;
}

namespace {

/// plan.png: the dynamic obstacles as traces (circles every second along
/// their motion while the session ran, polygons once, dashed while absent
/// is not drawn) and the sonar hits (echo points at the estimated pose, every
/// tenth tick).
void add_obstacle_traces(plot::Chart& view, const Scene& scene,
                         const std::vector<SessionSample>& log) {
  if (log.empty()) return;
  const double t0 = log.front().tick.t, t1 = log.back().tick.t;
  const plot::Rgba stroke = plot::palette(5);
  plot::Rgba fill = stroke;
  fill.a = 0.12;
  for (const DynamicObstacle& d : scene.dynamic_obstacles) {
    plot::Series trace("", stroke);
    trace.width = 1.0;
    trace.dashed = true;
    const double step = std::max(1.0, (t1 - t0) / 200.0);
    for (double t = t0; t <= t1; t += step) {
      const auto o = d.at(t);
      if (!o) {
        trace.x.push_back(NAN), trace.y.push_back(NAN);
        continue;
      }
      if (const auto* c = std::get_if<CircleObstacle>(&*o)) {
        view.circles.push_back({c->centre, c->r, fill, stroke, 1});
        trace.x.push_back(c->centre.x), trace.y.push_back(c->centre.y);
      } else {
        view.polygons.push_back({std::get<PolygonObstacle>(*o).points, fill, stroke, 1});
        break;  // polygons do not move
      }
    }
    if (!trace.x.empty()) view.series.push_back(trace);
  }
  if (!view.series.empty() && !scene.dynamic_obstacles.empty())
    view.series.back().label = "dynamic obstacles";
  plot::Series hits("sonar hits", plot::palette(4));
  hits.markers = true;
  hits.width = 0;
  for (std::size_t i = 0; i < log.size(); i += 10) {
    const TickRecord& k = log[i].tick;
    for (std::size_t j = 0; j < scene.sonars.size() && j < k.sonar_range.size(); ++j) {
      if (!std::isfinite(k.sonar_range[j])) continue;
      const Pose2& m = scene.sonars[j].mount;
      const Vec2 origin = k.estimate.position() + rotate(m.position(), k.estimate.phi);
      const Vec2 p = origin + rotate({k.sonar_range[j], 0.0}, k.estimate.phi + m.phi);
      hits.x.push_back(p.x), hits.y.push_back(p.y);
    }
  }
  if (!hits.x.empty()) view.series.push_back(hits);
}

nlohmann::json to_json(const SessionMetrics& m) {
  nlohmann::json missions = nlohmann::json::array();
  for (const auto& mm : m.missions) {
    const MissionInfo& mi = mm.mission;
    missions.push_back({{"id", mi.id},
                        {"status", mission_status_name(mi.status)},
                        {"end_reason", mi.end_reason},
                        {"goal", {{"x", mi.goal.x}, {"y", mi.goal.y}, {"phi", mi.goal.phi}}},
                        {"via", mi.via.size()},
                        {"started_t", mi.started_t},
                        {"ended_t", mi.ended_t},
                        {"duration_s", mi.ended_t - mi.started_t},
                        {"planned_duration_s", num(mi.planned_duration_s.value_or(NAN))},
                        {"blocked_s", mi.blocked_s},
                        {"replans", mi.replans},
                        {"final_position_error_mm", mi.final_position_error_mm},
                        {"final_heading_error_rad", mi.final_heading_error_rad},
                        {"true_final_position_error_mm", num(mm.true_final_position_error_mm)},
                        {"true_final_heading_error_rad", num(mm.true_final_heading_error_rad)},
                        {"rms_tracking_error_mm", mm.rms_tracking_error_mm},
                        {"max_tracking_error_mm", mm.max_tracking_error_mm}});
  }
  nlohmann::json errors = nlohmann::json::array();
  for (const auto& e : m.errors)
    errors.push_back({{"code", fault_code_name(e.code)}, {"message", e.message}, {"t", e.t}});
  return {{"scene", m.scene},
          {"backend", m.backend},
          {"stop_reason", m.stop_reason},
          {"duration_s", m.duration_s},
          {"ticks", m.ticks},
          {"loop_rate_hz", m.loop_rate_hz},
          {"loop_jitter_ms", m.loop_jitter_ms},
          {"overruns", m.overruns},
          {"missions_reached", m.reached},
          {"missions_failed", m.failed},
          {"missions_cancelled", m.cancelled},
          {"rms_tracking_error_mm", m.rms_tracking_error_mm},
          {"max_tracking_error_mm", m.max_tracking_error_mm},
          {"min_clearance_mm", num(m.min_clearance_mm)},
          {"contact", m.contact},
          {"dynamic_min_clearance_mm", num(m.dynamic_min_clearance_mm)},
          {"dynamic_min_clearance_moving_mm", num(m.dynamic_min_clearance_moving_mm)},
          {"protective_stops", m.protective_stops},
          {"slowdowns", m.slowdowns},
          {"replans", m.replans},
          {"time_lost_s", m.time_lost_s},
          {"tracker",
           {{"accepted", m.tracker.accepted},
            {"rejected", m.tracker.rejected},
            {"dropouts", m.tracker.dropouts}}},
          {"errors", errors},
          {"missions", missions}};
}

}  // namespace

Result<bool> write_session_report(const std::string& dir, const Scene& scene,
                                  const std::vector<SessionSample>& log, const SessionMetrics& m) {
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
    f << "t,mode,mission,x_true,y_true,phi_true,x_est,y_est,phi_est,x_ref,y_ref,phi_ref,vx_cmd,"
         "vy_cmd,omega_cmd,sonar0,sonar1,sonar2,sonar3,safety,x_tracker,y_tracker,phi_tracker,"
         "t_telemetry,vx_ramped,vy_ramped,omega_ramped,wheel_1,wheel_2,wheel_3,wheel_4,x_odometry,"
         "y_odometry,phi_odometry\n";
    for (const auto& s : log) {
      const Pose2 tr = s.truth.value_or(Pose2{NAN, NAN, NAN});
      const auto& k = s.tick;
      f << fmt::format("{:.4f},{},{},{},{},{},{},{},{},{},{},{},{},{},{}", k.t, mode_name(k.mode),
                       k.mission, csv(tr.x), csv(tr.y), csv(tr.phi), csv(k.estimate.x),
                       csv(k.estimate.y), csv(k.estimate.phi), csv(k.reference.x),
                       csv(k.reference.y), csv(k.reference.phi), csv(k.command.vx),
                       csv(k.command.vy), csv(k.command.omega))
        << fmt::format(",{},{},{},{},{}", csv(k.sonar_range[0]), csv(k.sonar_range[1]),
                       csv(k.sonar_range[2]), csv(k.sonar_range[3]), safety_mode_name(k.safety));
      const Pose2 tk = s.tracker.value_or(Pose2{NAN, NAN, NAN});
      f << fmt::format(",{},{},{}", csv(tk.x), csv(tk.y), csv(tk.phi));
      if (const auto& m = s.telemetry)
        f << fmt::format(",{:.4f},{},{},{},{},{},{},{},{},{},{}", m->t, csv(m->ramped.vx),
                         csv(m->ramped.vy), csv(m->ramped.omega), csv(m->wheel_speed[0]),
                         csv(m->wheel_speed[1]), csv(m->wheel_speed[2]), csv(m->wheel_speed[3]),
                         csv(m->odometry.x), csv(m->odometry.y), csv(m->odometry.phi));
      else
        f << ",,,,,,,,,,,";
      f << "\n";
    }
    if (!f) return R::fail("cannot write " + dir + "/log.csv");
  }
  const ConfigurationSpace space(scene);
  plot::Chart view =
      plot::scene_chart(scene, space,
                        fmt::format("{}: {} missions, driven path{}", scene.name, m.missions.size(),
                                    !log.empty() && log.back().truth ? " (true pose)" : ""));
  std::vector<Vec2> ref, driven;
  for (const auto& s : log) {
    if (moving(s.tick.mode))
      ref.push_back(s.tick.reference.position());
    else
      ref.push_back({NAN, NAN});
    if (s.tick.have_pose || s.truth) driven.push_back(best_pose(s).position());
  }
  view.series.push_back(plot::polyline("reference", ref, plot::palette(0), 2.0));
  view.series.push_back(plot::polyline("driven", driven, plot::palette(1), 1.2));
  add_obstacle_traces(view, scene, log);
  plot::Series goals("goals", plot::palette(3));
  goals.markers = true;
  goals.width = 0;
  for (const auto& mm : m.missions) {
    goals.x.push_back(mm.mission.goal.x);
    goals.y.push_back(mm.mission.goal.y);
  }
  view.series.push_back(goals);
  for (const char* ext : {".svg", ".png"})
    if (auto r = plot::save(dir + "/plan" + ext, {view}, 1, 900, 700); !r) return r;

  plot::Chart pose("Pose", "t [s]", "mm"),
      vel("Command (vehicle frame)", "t [s]", "mm/s, rad/s x 100"),
      err("Tracking error while moving", "t [s]", "mm");
  plot::Series x("x", plot::palette(0)), y("y", plot::palette(1)), xr("x ref", plot::palette(0)),
      yr("y ref", plot::palette(1)), vx("vx", plot::palette(0)), vy("vy", plot::palette(1)),
      w("omega x 100", plot::palette(2)), e("|p - p_ref|", plot::palette(3));
  xr.dashed = yr.dashed = true;
  for (const auto& s : log) {
    const Pose2& p = best_pose(s);
    for (auto* ser : {&x, &y, &xr, &yr, &vx, &vy, &w, &e}) ser->x.push_back(s.tick.t);
    x.y.push_back(p.x), y.y.push_back(p.y);
    xr.y.push_back(s.tick.reference.x), yr.y.push_back(s.tick.reference.y);
    vx.y.push_back(s.tick.command.vx), vy.y.push_back(s.tick.command.vy);
    w.y.push_back(100 * s.tick.command.omega);
    e.y.push_back(moving(s.tick.mode) ? (p.position() - s.tick.reference.position()).norm() : NAN);
  }
  pose.series = {xr, yr, x, y};
  vel.series = {vx, vy, w};
  err.series = {e};
  for (const char* ext : {".svg", ".png"})
    if (auto r = plot::save(dir + "/run" + ext, {pose, vel, err}, 1, 900, 300); !r) return r;
  return R::ok(true);
}

}  // namespace mecanum::service
