#include "io/tracker_client.hpp"

#include <httplib.h>

#include <cmath>

#include <fmt/format.h>

namespace mecanum::io {

Result<std::unique_ptr<TrackerClient>> TrackerClient::connect(const std::string& url,
                                                              std::chrono::milliseconds timeout) {
  using R = Result<std::unique_ptr<TrackerClient>>;
  const std::string prefix = "http://";
  if (url.rfind(prefix, 0) != 0)
    return R::fail(fmt::format("tracker URL '{}' must start with http://", url));
  std::string rest = url.substr(prefix.size());
  rest = rest.substr(0, rest.find('/'));
  const auto colon = rest.rfind(':');
  const std::string host = rest.substr(0, colon);
  int port = 80;
  if (colon != std::string::npos) {
    try {
      std::size_t used = 0;
      port = std::stoi(rest.substr(colon + 1), &used);
      if (used != rest.size() - colon - 1 || port <= 0 || port > 65535)
        throw std::invalid_argument("port");
    } catch (const std::exception&) {
      return R::fail(fmt::format("tracker URL '{}' has a bad port", url));
    }
  }
  if (host.empty()) return R::fail(fmt::format("tracker URL '{}' has no host", url));
  auto c = std::make_unique<httplib::Client>(host, port);
  c->set_keep_alive(true);
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(timeout);
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(timeout - s);
  c->set_connection_timeout(s.count(), us.count());
  c->set_read_timeout(s.count(), us.count());
  c->set_write_timeout(s.count(), us.count());
  return R::ok(std::unique_ptr<TrackerClient>(
      new TrackerClient(std::move(c), fmt::format("http://{}:{}", host, port))));
}

TrackerClient::TrackerClient(std::unique_ptr<httplib::Client> c, std::string base)
    : client_(std::move(c)), base_(std::move(base)) {}

TrackerClient::~TrackerClient() = default;

Result<nlohmann::json> TrackerClient::get_json(const std::string& target) {
  using R = Result<nlohmann::json>;
  auto res = client_->Get(target.c_str());
  if (!res)
    return R::fail(fmt::format("tracker {} does not answer {} ({})", base_, target,
                               httplib::to_string(res.error())));
  nlohmann::json j = nlohmann::json::parse(res->body, nullptr, false);
  if (j.is_discarded())
    return R::fail(fmt::format("tracker answered {} with something that is not JSON", target));
  if (res->status != 200) {
    const std::string why = j.is_object() && j.contains("error") && j["error"].is_string()
                                ? j["error"].get<std::string>()
                                : res->body;
    return R::fail(fmt::format("tracker: HTTP {} for {}: {}", res->status, target, why));
  }
  return R::ok(std::move(j));
}

Result<TrackerBody> TrackerClient::body(double dist, double tol) {
  using R = Result<TrackerBody>;
  const std::string target =
      tol > 0 ? fmt::format("/data?body={}${}", dist, tol) : fmt::format("/data?body={}", dist);
  const auto t0 = std::chrono::steady_clock::now();
  auto j = get_json(target);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!j) return R::fail(j.error());
  auto number = [&](const char* key, double& out) {
    const auto it = j->find(key);
    if (it == j->end() || !it->is_number()) return false;
    out = it->get<double>();
    return std::isfinite(out);
  };
  TrackerBody b;
  if (!number("x", b.pose.x) || !number("y", b.pose.y) || !number("phi", b.pose.phi))
    return R::fail(
        fmt::format("tracker answered garbage for {}: {}", target, j->dump().substr(0, 120)));
  if (!number("dist", b.dist)) b.dist = dist;
  b.round_trip_ms = ms;
  return R::ok(b);
}

TrackerPoller::TrackerPoller(std::unique_ptr<TrackerClient> client, double dist, double tol,
                             double rate_hz, std::function<double()> clock)
    : client_(std::move(client)),
      dist_(dist),
      tol_(tol),
      period_(1.0 / rate_hz),
      clock_(std::move(clock)) {
  thread_ = std::thread([this] { loop(); });
}

TrackerPoller::~TrackerPoller() {
  stop();
}

void TrackerPoller::stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

std::optional<TrackerPoller::Sample> TrackerPoller::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

void TrackerPoller::loop() {
  auto next = std::chrono::steady_clock::now();
  while (running_) {
    auto r = client_->body(dist_, tol_);
    ++requests_;
    Sample s{clock_(), std::nullopt, {}};
    if (r)
      s.body = *r;
    else
      ++failures_, s.error = r.error();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      latest_ = std::move(s);
    }
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(period_));
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;  // a slow answer: no burst to catch up
    std::this_thread::sleep_until(next);
  }
}

}  // namespace mecanum::io
