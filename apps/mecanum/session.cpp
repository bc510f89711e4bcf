#include "session.hpp"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "api/api_server.hpp"
#include "cli_util.hpp"
#include "service/session_report.hpp"

namespace mecanum::cli {
namespace {

std::atomic<int> g_signal{0};
std::atomic<bool> g_abort{false};

void on_signal(int signo) {
  int expected = 0;
  g_signal.compare_exchange_strong(expected, signo);
  g_abort = true;
}

/// Prints the service's events as they happen, and a live status line on a terminal.
class Console {
 public:
  explicit Console(std::string name) : name_(std::move(name)), tty_(isatty(STDOUT_FILENO) != 0) {}
  void update(const service::ServiceState& s) {
    bool printed = false;
    for (const auto& e : s.events) {
      if (e.seq <= seen_) continue;
      seen_ = e.seq;
      clear_line();
      fmt::print("  [{:7.2f} s] {}\n", e.t, e.text);
      printed = true;
    }
    // As they happen also into a pipe or a file (| tee, a test waiting for a line): stdout is
    // fully buffered there, and the events came out only at exit.
    if (printed) std::fflush(stdout);
    if (!tty_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now < next_line_) return;  // a live line 10 times a second is plenty
    next_line_ = now + std::chrono::milliseconds(100);
    std::string mission = "no mission";
    if (s.mission && !s.mission->ended())
      mission = fmt::format("mission {} {:5.1f} % eta {:5.1f} s", s.mission->id,
                            100 * s.mission->progress, s.mission->eta_s);
    fmt::print("\r  {:8} {}  speed {:4.0f} mm/s  error {:5.1f} mm   ", service::mode_name(s.mode),
               mission, s.speed, s.tracking_error_mm);
    std::fflush(stdout);
    dirty_ = true;
  }
  void clear_line() {
    if (dirty_) fmt::print("\r{:80}\r", "");
    dirty_ = false;
  }

 private:
  std::string name_;
  bool tty_;
  bool dirty_ = false;
  std::uint64_t seen_ = 0;
  std::chrono::steady_clock::time_point next_line_{};
};

void sleep_us(int us) {
  std::this_thread::sleep_for(std::chrono::microseconds(us));
}

int print_summary(const service::SessionMetrics& m) {
  for (const auto& mm : m.missions) {
    const auto& mi = mm.mission;
    const bool truth = std::isfinite(mm.true_final_position_error_mm);
    fmt::print(
        "  mission {:3}  {:10} final error {:6.2f} mm / {:.4f} rad{}  tracking RMS {:5.2f} mm "
        "(max {:5.1f})  {:6.2f} s (planned {:.2f} s, blocked {:.2f} s)\n",
        mi.id, mi.end_reason.empty() ? service::mission_status_name(mi.status) : mi.end_reason,
        truth ? mm.true_final_position_error_mm : mi.final_position_error_mm,
        truth ? mm.true_final_heading_error_rad : mi.final_heading_error_rad,
        truth ? " (true)" : " (est.)", mm.rms_tracking_error_mm, mm.max_tracking_error_mm,
        mi.ended_t - mi.started_t, mi.planned_duration_s.value_or(0.0), mi.blocked_s);
  }
  fmt::print(
      "  session    {:.1f} s, {} reached, {} failed, {} cancelled; min clearance {:.1f} mm{}; loop "
      "{:.1f} Hz (jitter {:.2f} ms)\n",
      m.duration_s, m.reached, m.failed, m.cancelled, m.min_clearance_mm,
      m.contact ? " (CONTACT)" : "", m.loop_rate_hz, m.loop_jitter_ms);
  return 0;
}

}  // namespace

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: blocking calls return EINTR
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

int signal_exit_code() {
  const int s = g_signal;
  return s == 0 ? 0 : 128 + s;
}

std::pair<std::string, int> parse_listen(const std::string& text, const std::string& what) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0)
    throw UsageError(fmt::format("{}: expected HOST:PORT, got '{}'", what, text));
  const std::string host = text.substr(0, colon), port = text.substr(colon + 1);
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
    throw UsageError(fmt::format("{}: port '{}' is not a number 0..65535", what, port));
  const int p = std::stoi(port);
  if (p > 65535) throw UsageError(fmt::format("{}: port {} is above 65535", what, p));
  return {host, p};
}

int run_session(const Scene& scene, std::unique_ptr<service::VehicleBackend> backend,
                const service::ServiceConfig& cfg, const SessionJob& job,
                const std::optional<vda5050::AdapterConfig>& vda_cfg) {
  const std::string backend_text = backend->describe();
  service::VehicleService svc(scene, std::move(backend), cfg);
  fmt::print("mecanum {}: scene '{}', {}\n", job.name, scene.name, backend_text);
  std::fflush(stdout);
  auto started = svc.start(g_abort);
  if (!started) {
    svc.shutdown();
    std::fprintf(stderr, "mecanum %s: %s\n", job.name.c_str(), started.error().c_str());
    return g_signal ? signal_exit_code() : 5;
  }
  std::unique_ptr<api::ApiServer> api;
  if (!job.listen.empty()) {
    const auto [host, port] = parse_listen(job.listen, "--listen");
    api::ApiOptions api_options;
    api_options.scene_out = job.scene_out;
    api = std::make_unique<api::ApiServer>(svc, api_options);
    auto bound = api->start(host, port);
    if (!bound) {
      svc.shutdown();
      std::fprintf(stderr, "mecanum %s: %s\n", job.name.c_str(), bound.error().c_str());
      return 2;
    }
    fmt::print("  API       http://{}:{}/api/state  (docs/api.md; events: /api/events)\n", host,
               *bound);
    fmt::print("  console   http://{}:{}/  (the operator console in a browser, docs/console.md)\n",
               host, *bound);
  }
  std::unique_ptr<vda5050::VdaAdapter> vda;
  if (vda_cfg) {
    vda = std::make_unique<vda5050::VdaAdapter>(svc, *vda_cfg);
    if (auto up = vda->start(); !up) {
      svc.shutdown();
      if (api) api->stop();
      std::fprintf(stderr, "mecanum %s: VDA 5050: %s\n", job.name.c_str(), up.error().c_str());
      return 2;
    }
    fmt::print("  VDA 5050  mqtt://{}:{}  {}\n", vda_cfg->host, vda_cfg->port, vda->topic("#"));
  }
  std::fflush(stdout);
  Console console(job.name);
  int code = 0;
  std::string stop_reason;
  if (job.missions.empty()) {
    while (!g_abort) {
      console.update(*svc.state());
      sleep_us(100000);
    }
  } else {
    for (const auto& m : job.missions) {
      const service::CommandResult r = svc.submit(m);
      if (!r.ok()) {
        console.clear_line();
        std::fprintf(stderr, "mecanum %s: mission refused: %s\n", job.name.c_str(),
                     r.message.c_str());
        code = 5;
        break;
      }
      // The engine bounds every mission (planning budget, settle limit, faults).
      for (;;) {
        const auto s = svc.state();
        console.update(*s);
        if (g_abort) break;
        if (s->mission && s->mission->id == r.mission_id && s->mission->ended()) {
          if (s->mission->status != service::MissionStatus::kReached)
            code = s->errors.empty() || s->errors.back().code != service::FaultCode::kNotSettled
                       ? 5
                       : 4;
          // The way stayed blocked by obstacles past the timeout (after a controlled stop).
          if (s->mission->end_reason.rfind("failed: blocked", 0) == 0) {
            code = 6;
            console.clear_line();
            std::fprintf(stderr, "mecanum %s: goal unreachable: %s\n", job.name.c_str(),
                         s->mission->end_reason.c_str());
          } else if (s->mission->end_reason.rfind("failed: timed out", 0) == 0) {
            console.clear_line();
            std::fprintf(stderr, "mecanum %s: mission %s\n", job.name.c_str(),
                         s->mission->end_reason.c_str());
          }
          break;
        }
        // Short: a simulation running faster than real time should not drive
        // on idle for long after the mission ended.
        sleep_us(200);
      }
      if (g_abort || code != 0) break;
    }
  }
  console.update(*svc.state());
  console.clear_line();
  // Tell the fleet first (OFFLINE, graceful disconnect), stop the vehicle, then the API, then the
  // report.
  if (vda) vda->stop();
  svc.shutdown();
  if (api) api->stop();
  if (g_signal) {
    code = signal_exit_code();
    stop_reason = g_signal == SIGINT ? "interrupted (SIGINT)" : "terminated (SIGTERM)";
  }
  const auto final_state = svc.state();
  service::SessionMetrics m = evaluate_session(scene, svc.log(), svc.history());
  m.backend = backend_text;
  m.overruns = static_cast<long>(svc.loop_overruns());
  m.tracker = final_state->tracker;
  m.errors = final_state->errors;
  m.stop_reason = !stop_reason.empty()                 ? stop_reason
                  : !final_state->errors.empty()       ? final_state->errors.back().message
                  : code == 0 && !job.missions.empty() ? "every mission reached its goal"
                                                       : "done";
  print_summary(m);
  if (auto w = write_session_report(job.report_dir, scene, svc.log(), m); !w) {
    std::fprintf(stderr, "mecanum %s: %s\n", job.name.c_str(), w.error().c_str());
    return code == 0 ? 1 : code;
  }
  fmt::print("  report    {}/ (metrics.json, log.csv, plan.svg/.png, run.svg/.png)\n",
             job.report_dir);
  fmt::print("  result    {}\n", m.stop_reason);
  return code;
}

}  // namespace mecanum::cli
