#pragma once
// The vehicle service's HTTP control API (docs/api.md): JSON in and out,
// a server-sent event stream of the state, on io/http_server. A front end
// only: it parses and shapes JSON and calls the service; every decision is
// the engine's.

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "core/result.hpp"
#include "io/http_server.hpp"
#include "service/vehicle_service.hpp"

namespace mecanum::api {

struct ApiOptions {
  double event_rate_hz = 25.0;  ///< state pushes on /api/events (wall clock)
  io::HttpServerOptions http;
  /// Where POST /api/scene/save writes the scene with the virtual obstacles
  /// (serve --scene-out); empty: saving on the server is refused (409).
  std::string scene_out;
};

class ApiServer {
 public:
  ApiServer(service::VehicleService& service, ApiOptions options = {});
  ~ApiServer();
  ApiServer(const ApiServer&) = delete;
  ApiServer& operator=(const ApiServer&) = delete;

  /// Listens on host:port (0 = any free port); returns the port.
  Result<int> start(const std::string& host, int port);
  void stop();
  /// The server (more routes can be added, e.g. the console's files).
  io::HttpServer& http() { return server_; }

  /// One request through the same routes, without a socket (tests of the
  /// JSON contract, and the exact place every route is defined).
  io::HttpResponse handle(io::HttpMethod method, const std::string& path, const std::string& body);

 private:
  void publisher();

  service::VehicleService& service_;
  ApiOptions options_;
  io::HttpServer server_;
  std::shared_ptr<io::EventStream> events_;
  std::atomic<bool> running_{false};
  std::thread publisher_;
};

}  // namespace mecanum::api
