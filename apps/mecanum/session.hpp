#pragma once
// What every driving command (serve, run, sim, demo) does around the vehicle
// service: signals, start-up, the API, missions one after the other (or
// serving until a signal), live status, the controlled stop, the report.
// The one code path; the commands differ only in their backend and missions.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "planning/scene.hpp"
#include "service/vehicle_backend.hpp"
#include "service/vehicle_service.hpp"
#include "vda5050/adapter.hpp"

namespace mecanum::cli {

struct SessionJob {
  std::string name;  ///< "serve", "run", ... for messages
  /// Driven one after the other; empty: serve until SIGINT/SIGTERM.
  std::vector<service::MissionRequest> missions;
  std::string listen;  ///< "HOST:PORT" of the HTTP API, empty: none
  std::string report_dir;
  std::string scene_out = {};  ///< where the console's "save scene" writes (empty: download only)
};

/// SIGINT and SIGTERM set a flag (and are remembered) instead of killing the process.
void install_signal_handlers();
/// 130 after SIGINT, 143 after SIGTERM, 0 if neither arrived.
int signal_exit_code();

/// Runs the session; returns the exit code: 0 every mission reached, 4 not
/// settled, 5 a fault or a failed mission, 130 / 143 interrupted by SIGINT / SIGTERM.
int run_session(const Scene& scene, std::unique_ptr<service::VehicleBackend> backend,
                const service::ServiceConfig& cfg, const SessionJob& job,
                const std::optional<vda5050::AdapterConfig>& vda = std::nullopt);
///< `vda`: the VDA 5050 front end (docs/vda5050.md): connects after start-up, says OFFLINE first
///< when the session stops.

/// "HOST:PORT" -> (host, port), or UsageError naming `what`.
std::pair<std::string, int> parse_listen(const std::string& text, const std::string& what);

}  // namespace mecanum::cli
