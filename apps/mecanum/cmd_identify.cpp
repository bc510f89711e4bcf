// mecanum identify LOG: the plant the drive loop acts on (wheel lag, firmware
// ramp, radio and tracker latency, slip) from a session's log.csv
// (control/plant_identification.hpp; docs/control.md "The plant").
#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <fstream>
#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
#include "control/plant_identification.hpp"
#include "report/plot.hpp"

namespace mecanum::cli {
namespace {

struct IdentifyOptions {
  std::string log, out, plot;
};

nlohmann::json to_json(const PlantModel& m) {
  return {{"round_trip_s", m.round_trip},
          {"radio_latency_s", m.radio_latency},
          {"ramp_accel_mm_s2", m.ramp_accel},
          {"ramp_reached", m.ramp_reached},
          {"wheel_lag_s", m.wheel_lag},
          {"motor_tau_s", m.motor_tau},
          {"command_to_tracker_s", m.command_to_tracker},
          {"tracker_latency_s", m.tracker_latency},
          {"forward_efficiency", m.forward_efficiency},
          {"sideways_efficiency", m.sideways_efficiency},
          {"rotation_efficiency", m.rotation_efficiency},
          {"rms_mm_s", {{"ramp", m.ramp_rms}, {"wheels", m.wheel_rms}, {"tracker", m.tracker_rms}}},
          {"reports", m.reports},
          {"tracker_samples", m.tracker_samples},
          {"moving_s", m.moving_s}};
}

/// Commanded vs measured vs model, vx and vy (vehicle frame), over time.
Result<bool> plot_model(const std::string& path, const PlantLog& log, const PlantModel& m) {
  const PlantPrediction p = predict_plant(log, MecanumConfig::nexus_vendor(), m);
  std::vector<plot::Chart> charts;
  for (int axis = 0; axis < 2; ++axis) {
    auto pick = [axis](const Twist2& w) { return axis == 0 ? w.vx : w.vy; };
    plot::Chart c(fmt::format("{}: command, ramped and wheel speed (measured, model)",
                              axis == 0 ? "vx" : "vy"),
                  "t [s]", "mm/s");
    plot::Series cmd("commanded", plot::palette(0)), rm("ramped (report)", plot::palette(1)),
        wm("wheels (report)", plot::palette(2)), wmod("wheels (model)", plot::palette(3));
    cmd.width = 1.0;
    wmod.dashed = true;
    for (std::size_t k = 0; k < log.t.size(); ++k) {
      cmd.x.push_back(log.t[k]);
      cmd.y.push_back(pick(log.command[k]));
    }
    for (std::size_t j = 0; j < p.t.size(); ++j) {
      rm.x.push_back(p.t[j]);
      rm.y.push_back(pick(p.ramped_measured[j]));
      wm.x.push_back(p.t[j]);
      wm.y.push_back(pick(p.wheels_measured[j]));
      wmod.x.push_back(p.t[j]);
      wmod.y.push_back(pick(p.wheels[j]));
    }
    c.series = {cmd, rm, wm, wmod};
    charts.push_back(std::move(c));
  }
  return plot::save(path, charts, 1, 1000, 360);
}

int run_identify(const IdentifyOptions& o) {
  std::ifstream in(o.log);
  if (!in) throw UsageError(fmt::format("cannot open '{}'", o.log));
  auto log = parse_plant_log(in);
  if (!log) throw UsageError(fmt::format("{}: {}", o.log, log.error()));
  auto m = identify_plant(*log, MecanumConfig::nexus_vendor());
  if (!m) throw UsageError(fmt::format("{}: {}", o.log, m.error()));
  fmt::print(
      "plant identified from {} ({:.1f} s of motion, {} status reports, {} tracker poses)\n"
      "  radio round trip      {:6.1f} ms (the radio one way {:.1f} ms: less {:.0f} ms of transfer "
      "and firmware tick, the same both ways)\n"
      "  firmware ramp         {}{:6.0f} mm/s^2{}\n"
      "  wheel lag             {:6.1f} ms (first order; the motors inside the firmware's speed "
      "loop: tau {:.1f} ms)\n"
      "  command -> tracker    {:6.1f} ms (tracker latency {:.1f} ms)\n"
      "  slip: forward {:.3f}, sideways {:.3f}, rotation {:.3f} (tracker / odometry)\n"
      "  fit RMS: ramp {:.1f}, wheels {:.1f}, tracker {:.1f} mm/s\n",
      o.log, m->moving_s, m->reports, m->tracker_samples, 1e3 * m->round_trip,
      1e3 * m->radio_latency, 1e3 * LinkTiming{}.overhead,
      m->ramp_reached ? "" : ">= ", m->ramp_accel, m->ramp_reached ? "" : " (never reached)",
      1e3 * m->wheel_lag, 1e3 * m->motor_tau, 1e3 * m->command_to_tracker, 1e3 * m->tracker_latency,
      m->forward_efficiency, m->sideways_efficiency, m->rotation_efficiency, m->ramp_rms,
      m->wheel_rms, m->tracker_rms);
  if (!o.out.empty()) {
    std::ofstream f(o.out);
    f << to_json(*m).dump(2) << "\n";
    if (!f) throw UsageError(fmt::format("cannot write '{}'", o.out));
  }
  if (!o.plot.empty())
    if (auto r = plot_model(o.plot, *log, *m); !r) throw UsageError(r.error());
  return 0;
}

}  // namespace

Command add_identify(CLI::App& parent) {
  auto o = std::make_shared<IdentifyOptions>();
  auto* app = parent.add_subcommand(
      "identify", "Identify the plant (wheel lag, ramp, latencies, slip) from a session's log.csv");
  app->add_option("log", o->log, "log.csv of a session report")->required();
  app->add_option("--out", o->out, "write the model as JSON");
  app->add_option("--plot", o->plot, "plot commanded vs measured vs model (.svg or .png)");
  return {app, [o] { return run_identify(*o); }};
}

}  // namespace mecanum::cli
