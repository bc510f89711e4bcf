#include "io/tracker_client.hpp"

#include "io/tracker_answer.hpp"

#include <httplib.h>

#include <cmath>

#include <fmt/format.h>

namespace mecanum::io {

const char* tracker_error_name(TrackerError e) {
  switch (e) {
    case TrackerError::kNotFound:
      return "not found";
    case TrackerError::kTimeout:
      return "timeout";
    case TrackerError::kUnreachable:
      return "unreachable";
    case TrackerError::kHttpStatus:
      return "HTTP status";
    case TrackerError::kGarbage:
      return "garbage";
    case TrackerError::kBadUrl:
      return "bad URL";
  }
  return "?";
}

bool is_dropout(TrackerError e) {
  return e != TrackerError::kGarbage && e != TrackerError::kBadUrl;
}

TrackerResult<std::unique_ptr<TrackerClient>> TrackerClient::connect(
    const std::string& url, std::chrono::milliseconds timeout) {
  TrackerClientOptions o;
  o.timeout = timeout;
  return connect(url, o);
}

TrackerResult<std::unique_ptr<TrackerClient>> TrackerClient::connect(
    const std::string& url, const TrackerClientOptions& options) {
  const auto timeout = options.timeout;
  using R = TrackerResult<std::unique_ptr<TrackerClient>>;
  const auto bad = [&](std::string why) { return R::fail(TrackerError::kBadUrl, std::move(why)); };
  const std::string prefix = "http://";
  if (url.rfind(prefix, 0) != 0)
    return bad(fmt::format("tracker URL '{}' must start with http://", url));
  if (timeout.count() <= 0) return bad("tracker timeout must be > 0 ms");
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
      return bad(fmt::format("tracker URL '{}' has a bad port", url));
    }
  }
  if (host.empty()) return bad(fmt::format("tracker URL '{}' has no host", url));
  auto c = std::make_unique<httplib::Client>(host, port);
  c->set_keep_alive(options.keep_alive);
  // Our requests are small and must leave at once; Nagle would hold a write
  // that follows an unacknowledged one (see TrackerClientOptions::keep_alive
  // for the server's side of the same effect).
  c->set_tcp_nodelay(true);
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(timeout);
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(timeout - s);
  c->set_connection_timeout(s.count(), us.count());
  c->set_read_timeout(s.count(), us.count());
  c->set_write_timeout(s.count(), us.count());
  return R::ok(std::unique_ptr<TrackerClient>(
      new TrackerClient(std::move(c), fmt::format("http://{}:{}", host, port), timeout)));
}

TrackerClient::TrackerClient(std::unique_ptr<httplib::Client> c, std::string base,
                             std::chrono::milliseconds timeout)
    : client_(std::move(c)), base_(std::move(base)), timeout_(timeout) {}

TrackerClient::~TrackerClient() = default;

void TrackerClient::interrupt() {
  client_->stop();
}

TrackerResult<nlohmann::json> TrackerClient::get_json(const std::string& target) {
  using R = TrackerResult<nlohmann::json>;
  std::string body;
  bool too_big = false;
  const auto t0 = std::chrono::steady_clock::now();
  // The body is collected here, not by httplib, so that a huge answer is cut
  // off after kMaxAnswerBytes instead of filling the memory.
  auto res = client_->Get(target.c_str(), [&](const char* data, std::size_t n) {
    if (body.size() + n > kMaxAnswerBytes) {
      too_big = true;
      return false;
    }
    body.append(data, n);
    return true;
  });
  if (too_big)
    return R::fail(TrackerError::kGarbage,
                   fmt::format("tracker answered {} with more than {} bytes: garbage", target,
                               kMaxAnswerBytes));
  if (!res) {
    const auto err = res.error();
    const auto waited = std::chrono::steady_clock::now() - t0;
    // httplib reports a read timeout as a read error: the time spent tells them apart.
    const bool timed_out = err == httplib::Error::ConnectionTimeout ||
                           (err == httplib::Error::Read && waited >= timeout_ * 9 / 10);
    return R::fail(timed_out ? TrackerError::kTimeout : TrackerError::kUnreachable,
                   fmt::format("tracker {} does not answer {} ({}{})", base_, target,
                               httplib::to_string(err), timed_out ? ", timeout" : ""));
  }
  return tracker_json_answer(target, res->status, body);
}

TrackerResult<TrackerBody> TrackerClient::body(double dist, double tol) {
  using R = TrackerResult<TrackerBody>;
  const std::string target =
      tol > 0 ? fmt::format("/data?body={}${}", dist, tol) : fmt::format("/data?body={}", dist);
  const auto t0 = std::chrono::steady_clock::now();
  auto j = get_json(target);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!j) return R::fail(j.kind(), j.error());
  auto b = tracker_body_from_json(target, *j, dist);
  if (!b) return b;
  TrackerBody out = *b;
  out.round_trip_ms = ms;
  return R::ok(out);
}

TrackerPoller::TrackerPoller(std::unique_ptr<TrackerClient> client, double dist, double tol,
                             double rate_hz, std::function<double()> clock)
    : client_(std::move(client)),
      dist_(dist),
      tol_(tol),
      period_(rate_hz > 0 && std::isfinite(rate_hz) ? 1.0 / rate_hz : 0.01),
      clock_(std::move(clock)) {
  thread_ = std::thread([this] { loop(); });
}

TrackerPoller::~TrackerPoller() {
  stop();
}

void TrackerPoller::stop() {
  {
    std::lock_guard<std::mutex> lock(wake_mutex_);
    running_ = false;
  }
  wake_.notify_all();
  if (!thread_.joinable()) return;
  // A slow tracker must not hold the caller: cut the request in flight. The
  // thread may be just about to start one when the first cut lands, so cut
  // again every few milliseconds until it has left its loop.
  for (;;) {
    client_->interrupt();
    std::unique_lock<std::mutex> lock(wake_mutex_);
    if (wake_.wait_for(lock, std::chrono::milliseconds(5), [this] { return finished_; })) break;
  }
  thread_.join();
}

std::optional<TrackerPoller::Sample> TrackerPoller::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

void TrackerPoller::loop() {
  auto next = std::chrono::steady_clock::now();
  while (running_) {
    auto r = client_->body(dist_, tol_);
    if (!running_) break;  // interrupted by stop(): not a sample
    ++requests_;
    Sample s;
    s.t_receive = clock_();
    if (r) {
      s.body = *r;
    } else {
      ++failures_;
      s.error = r.error();
      s.error_kind = r.kind();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      latest_ = std::move(s);
    }
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(period_));
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;  // a slow answer: no burst to catch up
    std::unique_lock<std::mutex> lock(wake_mutex_);
    wake_.wait_until(lock, next, [this] { return !running_; });
  }
  {
    std::lock_guard<std::mutex> lock(wake_mutex_);
    finished_ = true;
  }
  wake_.notify_all();
}

}  // namespace mecanum::io
