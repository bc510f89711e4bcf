#include "drive_ui.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <memory>

#include "cli_util.hpp"

namespace mecanum::cli {

ProgressFn status_line() {
  const bool tty = isatty(STDOUT_FILENO) != 0;
  auto next_quarter = std::make_shared<int>(1);
  return [tty, next_quarter](double t, double progress, double speed, double error) {
    const std::string line = fmt::format(
        "  driving   t {:6.2f} s  progress {:5.1f} %  speed {:5.0f} mm/s  error {:5.1f} mm", t,
        100 * progress, speed, error);
    if (tty) {
      fmt::print("\r{}", line);
      std::fflush(stdout);
    } else if (progress * 4 >= *next_quarter) {
      fmt::print("{}\n", line);
      ++*next_quarter;
    }
  };
}

int finish_run(const Scene& scene, const RunResult& r, const std::string& dir) {
  if (isatty(STDOUT_FILENO)) fmt::print("\n");
  const auto& m = r.metrics;
  fmt::print("  result    {}\n", r.message.empty() ? drive_status_name(r.status) : r.message);
  if (!r.trajectory) return drive_status_exit_code(r.status);
  fmt::print(
      "            final error {:.2f} mm / {:.4f} rad, tracking RMS {:.2f} mm (max {:.2f}), min "
      "clearance {:.0f} mm\n",
      m.final_position_error_mm, m.final_heading_error_rad, m.rms_tracking_error_mm,
      m.max_tracking_error_mm, m.min_clearance_mm);
  fmt::print(
      "            {:.2f} s driven for {:.2f} s planned, loop {:.1f} Hz (jitter {:.2f} ms), {} "
      "dropouts, {} outliers rejected\n",
      m.duration_s, m.planned_duration_s, m.loop_rate_hz, m.loop_jitter_ms, m.tracker_dropouts,
      m.tracker_outliers);
  const auto space = ConfigurationSpace::vehicle_outline(scene);
  if (auto w = write_run_report(dir, scene, space, r.path, *r.trajectory, r.log, m); !w)
    throw UsageError(w.error());
  fmt::print("  report    {}/ (metrics.json, log.csv, plan.svg/.png, run.svg/.png)\n", dir);
  return drive_status_exit_code(r.status);
}

}  // namespace mecanum::cli
