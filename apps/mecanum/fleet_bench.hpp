#pragma once
// The scale benchmark of mecanum fleet-sim --bench: rounds of orders to every
// simulated vehicle over the broker, each order's answer (the first state that
// names it: accepted; or an error that references it: rejected) timed from the
// fleet client's side, the CPU of the process, and a log line per order.

#include <memory>
#include <string>
#include <vector>

#include "planning/scene.hpp"
#include "service/vehicle_service.hpp"
#include "vda5050/adapter.hpp"

namespace mecanum::cli {

struct FleetVehicle {
  std::string serial;
  Pose2 start;
  std::unique_ptr<service::VehicleService> svc;
  std::unique_ptr<vda5050::VdaAdapter> vda;
};

struct FleetBenchOptions {
  int rounds = 10;
  std::string manufacturer = "mecanum";
  /// s an order may go unanswered before the bench gives up on it (then: failure).
  double answer_timeout_s = 5.0;
  /// s the bench waits for every vehicle to finish a round's order before it cancels it.
  double idle_timeout_s = 10.0;
  /// Drive distance of the driving rounds (mm, along +x and back).
  double drive_mm = 100.0;
  /// One JSON line per order (empty: none).
  std::string log_path;
};

/// Runs the benchmark, prints its report; 0 when every order was answered (accepted or rejected
/// with an error naming it), 5 when one was not.
int run_fleet_bench(const FleetBenchOptions& o, const vda5050::AdapterConfig& base,
                    std::vector<FleetVehicle>& fleet, const Scene& scene);

}  // namespace mecanum::cli
