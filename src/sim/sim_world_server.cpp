#include "sim/sim_world_server.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "report/scene_chart.hpp"
#include "sim/tracker_api.hpp"

namespace mecanum::sim {

Result<std::unique_ptr<SimWorldServer>> SimWorldServer::start(const Scene& scene,
                                                              const SimWorldOptions& options) {
  using R = Result<std::unique_ptr<SimWorldServer>>;
  auto pty = io::Pty::open();
  if (!pty) return R::fail(pty.error());
  std::unique_ptr<SimWorldServer> s(new SimWorldServer(scene, options, std::move(pty).take()));
  if (!options.link.empty()) {
    if (auto l = s->pty_.link(options.link); !l) return R::fail(l.error());
  }
  auto port = s->http_.start(options.host, options.port);
  if (!port) return R::fail(port.error());
  s->port_ = *port;
  s->thread_ = std::thread([p = s.get()] { p->loop(); });
  return R::ok(std::move(s));
}

SimWorldServer::SimWorldServer(const Scene& scene, const SimWorldOptions& options, io::Pty pty)
    : scene_(scene),
      options_(options),
      world_(scene, options.world),
      pty_(std::move(pty)),
      http_([this](const std::string& path, const std::string& query) {
        return handle(path, query);
      }) {}

SimWorldServer::~SimWorldServer() {
  stop();
}

void SimWorldServer::stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
  http_.stop();
}

Pose2 SimWorldServer::true_pose() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return world_.vehicle().pose();
}

double SimWorldServer::sim_time() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return world_.now();
}

std::string SimWorldServer::collision() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return world_.vehicle().collision();
}

void SimWorldServer::loop() {
  using Clock = std::chrono::steady_clock;
  // The world may fall behind the wall clock by at most this much; what it
  // cannot catch up beyond (a CPU-bound world: the AVR binary in simavr on a
  // busy machine) is dropped, so the host sees a slower vehicle, never a
  // backlog of stale replies.
  constexpr double kMaxBehind = 0.1;
  const auto t0 = Clock::now();
  auto next = t0;
  while (running_) {
    next += std::chrono::milliseconds(1);
    std::this_thread::sleep_until(next);
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count() - dropped_time();
    // Catch up with the wall clock, at most 50 ms per pass (a stalled host
    // process must not make the simulation jump), one physics millisecond at
    // a time: the host's bytes enter the link when they were written (lines
    // read together would arrive back to back, a backlog to the firmware),
    // and a tracker request never waits long for the lock.
    int steps = static_cast<int>(std::clamp(std::floor((wall - sim_time()) * 1000.0), 0.0, 50.0));
    do {
      const std::string in = pty_.read();
      std::string out;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        world_.host_write(in);
        if (steps > 0) world_.advance(0.001);
        out = world_.host_read();
      }
      if (!out.empty()) pty_.write(out);
    } while (--steps > 0 && running_);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (wall - world_.now() > kMaxBehind) dropped_ += wall - world_.now() - kMaxBehind;
    }
    if (Clock::now() - next > std::chrono::milliseconds(100))
      next = Clock::now();  // overrun: resync
  }
}

double SimWorldServer::dropped_time() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

std::string SimWorldServer::render_image() const {
  const ConfigurationSpace space = ConfigurationSpace::vehicle_outline(scene_);
  plot::Chart c = plot::scene_chart(
      scene_, space, fmt::format("2dTracker (simulated) t = {:.2f} s", world_.now()));
  // What the camera sees now and the planner does not know: dynamic obstacles
  // where they are, other vehicles of the hall.
  const plot::Rgba moving{0.85, 0.45, 0.1, 1};
  for (const DynamicObstacle& d : scene_.dynamic_obstacles) {
    const auto o = d.at(world_.now());
    if (!o) continue;
    if (const auto* k = std::get_if<CircleObstacle>(&*o))
      c.circles.push_back({k->centre, k->r, moving, moving, 1});
    else
      c.polygons.push_back({std::get<PolygonObstacle>(*o).points, moving, moving, 1});
  }
  for (const VehicleDisc& v : world_.other_vehicles())
    c.circles.push_back({v.centre, v.r, {0.5, 0.5, 0.5, 0.35}, {0.3, 0.3, 0.3, 1}, 1});
  TrackerView view{world_.now(), world_.tracker(), options_.body_distance, true};
  for (const Marker& m : visible_markers(view))
    c.circles.push_back({{m.x, m.y}, std::max(m.r, 12.0), {0.1, 0.1, 0.1, 1}, {1, 1, 1, 1}, 2});
  const Pose2 p = world_.vehicle().pose();
  c.circles.push_back(
      {p.position(), scene_.vehicle_radius, {0.2, 0.5, 0.9, 0.25}, {0.2, 0.5, 0.9, 1}, 1});
  c.series.push_back(plot::polyline(
      "vehicle heading", {p.position(), p.position() + rotate({scene_.vehicle_radius, 0}, p.phi)},
      plot::palette(0), 2.0));
  auto png = plot::render_png({c}, 1, 832, 640);
  return png ? *png : std::string();
}

io::HttpResponse SimWorldServer::handle(const std::string& path, const std::string& query) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (path == "/image.png") {
    std::string png = render_image();
    if (png.empty()) return {500, "application/json", "{\"error\": \"rendering failed\"}\n"};
    return {200, "image/png", std::move(png)};
  }
  TrackerView view{world_.now(), world_.tracker(), options_.body_distance, true};
  const HttpReply r = tracker_request(path, query, view);
  return {r.status, r.content_type, r.body};
}

}  // namespace mecanum::sim
