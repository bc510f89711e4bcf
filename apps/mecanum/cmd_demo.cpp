// mecanum demo: what `make demo` runs. Starts `mecanum sim-world` as a real
// process (the 2dTracker API over HTTP on loopback, the vehicle's firmware on
// a pty) and runs the vehicle service against it exactly as in the lab, with
// the HTTP API open: the scene's mission, then back to the start; then the
// simulator stops and the report is written.
#include <fmt/format.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <thread>

#include "cli_util.hpp"
#include "commands.hpp"
#include "service/lab_backend.hpp"
#include "session.hpp"
#include "sim/sim_backend.hpp"

namespace mecanum::cli {
namespace {

struct DemoOptions {
  std::string scene = std::string(MECANUM_SOURCE_DIR) + "/scenes/demo-hall.yaml";
  std::string report, planner = "visibility", listen = "127.0.0.1:0";
  std::uint64_t seed = 1;
  bool interactive = false;
  std::string scene_out;
  std::string firmware;  ///< AVR ELF for the simulated vehicle (processor in the loop)
  bool no_sonars = false;
};

/// 127.0.0.1:8080 when it is free, else any free port (the URL is printed).
std::string interactive_listen() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "127.0.0.1:0";
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(8080);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  const bool free = bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  close(fd);
  return free ? "127.0.0.1:8080" : "127.0.0.1:0";
}

/// demo --interactive: the simulated lab in this process (the true pose shows on the
/// console) with the console open, no missions of its own, until Ctrl-C.
int run_interactive(const DemoOptions& o) {
  const auto scene = load_session_scene(o.scene, o.no_sonars);
  if (!scene) throw UsageError(scene.error());
  const std::string listen = o.listen == "127.0.0.1:0" ? interactive_listen() : o.listen;
  parse_listen(listen, "--listen");
  install_signal_handlers();
  fmt::print("mecanum demo --interactive: scene '{}', open the console URL below; Ctrl-C ends\n",
             scene->name);
  sim::WorldConfig w;
  w.seed = o.seed;
  w.vehicle.firmware_elf = o.firmware;
  service::ServiceConfig cfg;
  cfg.engine.planner.planner = o.planner;
  cfg.engine.planner.seed = o.seed;
  return run_session(
      *scene, std::make_unique<sim::SimBackend>(*scene, w, 1.0), cfg,
      {"demo", {}, listen, o.report.empty() ? default_report_dir() : o.report, o.scene_out});
}

/// The simulator child process; stopped (SIGTERM, then SIGKILL) when destroyed.
class SimWorldProcess {
 public:
  SimWorldProcess(const std::string& scene, const std::string& link, std::uint64_t seed,
                  const std::string& firmware) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      dup2(fds[1], STDOUT_FILENO);
      close(fds[0]);
      close(fds[1]);
      const std::string s = std::to_string(seed);
      if (firmware.empty())
        execl("/proc/self/exe", "mecanum", "sim-world", "--scene", scene.c_str(), "--port", "0",
              "--link", link.c_str(), "--seed", s.c_str(), static_cast<char*>(nullptr));
      else
        execl("/proc/self/exe", "mecanum", "sim-world", "--scene", scene.c_str(), "--port", "0",
              "--link", link.c_str(), "--seed", s.c_str(), "--firmware", firmware.c_str(),
              static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fds[1]);
    out_ = fds[0];
  }
  ~SimWorldProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      for (int i = 0; i < 40 && waitpid(pid_, nullptr, WNOHANG) == 0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (waitpid(pid_, nullptr, WNOHANG) == 0) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
      }
    }
    if (out_ >= 0) close(out_);
  }
  /// Reads the child's start-up lines until it printed its serial port (bounded).
  std::string wait_ready(std::chrono::milliseconds limit) {
    std::string text;
    const auto end = std::chrono::steady_clock::now() + limit;
    while (text.find("\nserial:") == std::string::npos && std::chrono::steady_clock::now() < end) {
      pollfd p{out_, POLLIN, 0};
      if (poll(&p, 1, 100) <= 0) continue;
      char buf[512];
      const ssize_t n = read(out_, buf, sizeof buf);
      if (n <= 0) break;  // the child died
      text.append(buf, static_cast<std::size_t>(n));
    }
    return text;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
};

int run_demo(const DemoOptions& o) {
  require_firmware(o.firmware);
  if (o.interactive) return run_interactive(o);
  const auto scene = load_session_scene(o.scene, o.no_sonars);
  if (!scene) throw UsageError(scene.error());
  char dir_template[] = "/tmp/mecanum-demo-XXXXXX";
  const char* tmp = mkdtemp(dir_template);
  if (!tmp) throw std::runtime_error("mkdtemp failed");
  const std::string link = std::string(tmp) + "/vehicle";
  parse_listen(o.listen, "--listen");
  install_signal_handlers();

  fmt::print("mecanum demo: scene '{}' ({:.0f} x {:.0f} mm, {} obstacles), simulated lab{}\n",
             scene->name, scene->workspace.xmax - scene->workspace.xmin,
             scene->workspace.ymax - scene->workspace.ymin, scene->obstacles.size(),
             o.firmware.empty() ? "" : ", vehicle firmware " + o.firmware + " in simavr");
  // The lab's directory goes once sim-world has stopped (its pty link lives there), on
  // every way out of this block.
  const int code = [&] {
    SimWorldProcess world(o.scene, link, o.seed, o.firmware);
    const std::string banner = world.wait_ready(std::chrono::seconds(5));
    const auto at = banner.find("tracker: ");
    const auto slash = at == std::string::npos ? at : banner.find("/index.html", at);
    if (slash == std::string::npos) {
      std::fprintf(stderr, "mecanum demo: sim-world did not start:\n%s\n", banner.c_str());
      return 1;
    }
    service::LabConfig lab;
    lab.tracker_url = banner.substr(at + 9, slash - at - 9);
    lab.serial = link;
    fmt::print("  sim-world tracker {}, vehicle {}\n", lab.tracker_url, link);
    auto backend = service::LabBackend::create(lab);
    if (!backend) {
      std::fprintf(stderr, "mecanum demo: %s\n", backend.error().c_str());
      return 1;
    }
    service::ServiceConfig cfg;
    cfg.engine.planner.planner = o.planner;
    cfg.engine.planner.seed = o.seed;
    return run_session(*scene, std::move(backend).take(), cfg,
                       {"demo",
                        {{scene->goal, {}}, {scene->start, {}}},
                        o.listen,
                        o.report.empty() ? default_report_dir() : o.report,
                        o.scene_out});
  }();  // sim-world stops here
  ::rmdir(tmp);
  return code;
}
}  // namespace

Command add_demo(CLI::App& parent) {
  auto o = std::make_shared<DemoOptions>();
  auto* app = parent.add_subcommand(
      "demo",
      "Drive the demo scene in the simulated lab (sim-world + the vehicle service) and report");
  app->add_option("--scene", o->scene, "scene file")->capture_default_str();
  app->add_option("--planner", o->planner, "path planner")
      ->check(CLI::IsMember(planner_names()))
      ->capture_default_str();
  app->add_option("--seed", o->seed, "random seed of the simulated lab")->capture_default_str();
  app->add_option("--report", o->report, "report directory (default reports/<timestamp>)");
  app->add_option("--listen", o->listen, "HOST:PORT of the HTTP API (port 0: any free one)")
      ->capture_default_str();
  app->add_flag("--interactive", o->interactive,
                "the simulated lab with the operator console, no missions of its own, until "
                "Ctrl-C (listens on 127.0.0.1:8080, or a free port)");
  add_firmware_option(*app, o->firmware);
  add_no_sonars_option(*app, o->no_sonars);
  app->add_option("--scene-out", o->scene_out,
                  "with --interactive: where the console's \"save scene\" writes");
  return {app, [o] { return run_demo(*o); }};
}

}  // namespace mecanum::cli
