#pragma once
// The simulated lab in real time behind the hardware's own interfaces: the
// 2dTracker REST API over HTTP on 127.0.0.1 and the firmware protocol on a
// pty, both fed by the lockstep models advanced with the wall clock.

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "io/http_server.hpp"
#include "io/pty.hpp"
#include "sim/lockstep_world.hpp"

namespace mecanum::sim {

struct SimWorldOptions {
  std::string host = "127.0.0.1";
  int port = 1201;            ///< 0 = any free port
  std::string link;           ///< optional symlink to the pty
  double body_distance = 53;  ///< mm between the vehicle's two markers (the thesis' value)
  WorldConfig world;
};

class SimWorldServer {
 public:
  static Result<std::unique_ptr<SimWorldServer>> start(const Scene& scene,
                                                       const SimWorldOptions& options);
  ~SimWorldServer();

  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] const std::string& serial_path() const { return pty_.path(); }
  [[nodiscard]] Pose2 true_pose() const;
  [[nodiscard]] double sim_time() const;
  /// Wall-clock seconds the world could not keep up with and skipped (it then
  /// runs slower than real time; 0 unless the machine is too slow for it).
  [[nodiscard]] double dropped_time() const;
  /// Why the vehicle stopped against an obstacle or the border (empty while free).
  [[nodiscard]] std::string collision() const;
  void stop();

 private:
  SimWorldServer(const Scene& scene, const SimWorldOptions& options, io::Pty pty);
  void loop();
  io::HttpResponse handle(const std::string& path, const std::string& query);
  std::string render_image() const;  // called with mutex_ held

  Scene scene_;
  SimWorldOptions options_;
  mutable std::mutex mutex_;
  LockstepWorld world_;
  io::Pty pty_;
  io::HttpServer http_;
  int port_ = 0;
  std::atomic<bool> running_{true};
  double dropped_ = 0;  ///< guarded by mutex_
  std::thread thread_;
};

}  // namespace mecanum::sim
