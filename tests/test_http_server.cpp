// The HTTP server over real sockets on 127.0.0.1 (free ports): routing, the
// refusals with JSON errors, event streams, and responsiveness while many
// clients (streams, idle keep-alive, half-sent requests) are connected.
// Clients are raw POSIX sockets, so malformed and half-sent requests can be
// made; every read has a deadline.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "io/event_stream.hpp"
#include "io/http_server.hpp"

using namespace mecanum;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

namespace {

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// Polls `f` every 5 ms until it returns true, at most `limit`.
template <typename F>
bool eventually(F f, std::chrono::milliseconds limit = 2000ms) {
  for (auto end = Clock::now() + limit; Clock::now() < end;) {
    if (f()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return f();
}

struct Reply {
  int status = 0;
  std::string head;  // status line and headers
  std::string body;
  [[nodiscard]] std::string header(const std::string& name) const {
    std::string lower = head;
    std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
    std::string key = fmt::format("\r\n{}:", name);
    std::transform(key.begin(), key.end(), key.begin(), ::tolower);
    const auto p = lower.find(key);
    if (p == std::string::npos) return {};
    const auto b = head.find_first_not_of(' ', p + key.size());
    return head.substr(b, head.find("\r\n", b) - b);
  }
  [[nodiscard]] std::string error() const {
    const json j = json::parse(body, nullptr, false);
    return j.is_object() && j.contains("error") ? j["error"].get<std::string>() : "<no error>";
  }
};

/// A client connection on 127.0.0.1 made of plain POSIX calls.
class Client {
 public:
  explicit Client(int port) : fd_(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0)) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    const int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  ~Client() { ::close(fd_); }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;
  [[nodiscard]] bool connected() const { return connected_; }
  [[nodiscard]] int fd() const { return fd_; }

  bool send(std::string_view s) const {
    while (!s.empty()) {
      const ssize_t n = ::send(fd_, s.data(), s.size(), MSG_NOSIGNAL);
      if (n <= 0) return false;
      s.remove_prefix(static_cast<std::size_t>(n));
    }
    return true;
  }
  /// Reads what is there within `wait` (nothing more once something arrived
  /// and no more follows right away). False when the peer closed.
  bool read_some(std::chrono::milliseconds wait) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(wait.count())) <= 0) return true;
    char buf[16384];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
    if (n <= 0) return false;
    data_.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  /// Reads until `done(data)` or the peer closes or `limit` passes.
  bool read_until(const std::function<bool(const std::string&)>& done,
                  std::chrono::milliseconds limit = 2000ms) {
    const auto end = Clock::now() + limit;
    while (!done(data_)) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
      if (left <= 0ms) return false;
      if (!read_some(left)) return done(data_);
    }
    return true;
  }
  /// One complete response (Content-Length framed), removed from the buffer.
  Reply reply(std::chrono::milliseconds limit = 2000ms) {
    std::size_t total = 0;
    read_until(
        [&](const std::string& d) {
          const auto end = d.find("\r\n\r\n");
          if (end == std::string::npos) return false;
          Reply r;
          r.head = d.substr(0, end);
          const std::string len = r.header("Content-Length");
          total = end + 4 + (len.empty() ? 0 : std::stoul(len));
          return d.size() >= total;
        },
        limit);
    Reply r;
    if (total == 0 || data_.size() < total) return r;
    const auto end = data_.find("\r\n\r\n");
    r.head = data_.substr(0, end);
    r.body = data_.substr(end + 4, total - end - 4);
    r.status = std::stoi(r.head.substr(9, 3));
    data_.erase(0, total);
    return r;
  }
  Reply exchange(const std::string& request, std::chrono::milliseconds limit = 2000ms) {
    if (!send(request)) return {};
    return reply(limit);
  }
  /// True when the server closes the connection within `limit`.
  bool closed_within(std::chrono::milliseconds limit) {
    const auto end = Clock::now() + limit;
    while (Clock::now() < end) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
      if (!read_some(std::max(left, 1ms))) return true;
    }
    return false;
  }
  std::string& data() { return data_; }

 private:
  int fd_;
  bool connected_ = false;
  std::string data_;
};

std::string get(const std::string& target) {
  return "GET " + target + " HTTP/1.1\r\nHost: t\r\n\r\n";
}
std::string with_body(const std::string& method, const std::string& target,
                      const std::string& body) {
  return fmt::format(
      "{} {} HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n"
      "Content-Length: {}\r\n\r\n{}",
      method, target, body.size(), body);
}

/// A server with the vehicle service's shape of API.
struct Service {
  explicit Service(io::HttpServerOptions o = {}, io::EventStreamOptions e = {}) : server(o) {
    using io::HttpMethod;
    using io::HttpRequest;
    using io::HttpResponse;
    server.route(HttpMethod::get, "/api/state", [](const HttpRequest& r) {
      return HttpResponse::json(200, json{{"state", "idle"}, {"query", r.query}}.dump());
    });
    server.route(HttpMethod::post, "/api/missions", [](const HttpRequest& r) {
      return HttpResponse::json(201,
                                json{{"body", r.body}, {"type", r.header("content-type")}}.dump());
    });
    for (const char* p : {"/api/pause", "/api/resume", "/api/cancel", "/api/estop", "/api/unlock"})
      server.route(HttpMethod::post, p, [p](const HttpRequest&) {
        ++commands;
        return HttpResponse::json(200, json{{"done", p}}.dump());
      });
    server.route(HttpMethod::put, "/api/obstacles", [](const HttpRequest& r) {
      return HttpResponse::json(200, json{{"put", r.body.size()}}.dump());
    });
    server.route(HttpMethod::del, "/api/missions", [](const HttpRequest&) {
      return HttpResponse{204, "application/json", ""};
    });
    server.route_prefix(HttpMethod::get, "/static/", [](const HttpRequest& r) {
      return HttpResponse{200, "text/plain", "static " + r.path};
    });
    server.route_prefix(HttpMethod::get, "/static/js/", [](const HttpRequest& r) {
      return HttpResponse{200, "text/javascript", "js " + r.path};
    });
    server.route(HttpMethod::get, "/throw",
                 [](const HttpRequest&) -> HttpResponse { throw std::runtime_error("boom"); });
    server.route(HttpMethod::get, "/throw-int",
                 [](const HttpRequest&) -> HttpResponse { throw 42; });
    server.route(HttpMethod::get, "/bad-status", [](const HttpRequest&) {
      return HttpResponse{7, "text/plain", "x"};
    });
    events = server.event_stream("/api/events", e);
    auto p = server.start("127.0.0.1", 0);
    EXPECT_TRUE(p) << p.error();
    port = p ? *p : 0;
  }
  io::HttpServer server;
  std::shared_ptr<io::EventStream> events;
  int port = 0;
  static inline std::atomic<int> commands{0};
};

/// Opens an event stream on `c` and waits for its ": connected" comment.
bool open_stream(Client& c) {
  return c.send(get("/api/events")) &&
         c.read_until([](const std::string& d) { return d.find(": connected") != d.npos; });
}

std::size_t count(const std::string& s, std::string_view what) {
  std::size_t n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + what.size())) ++n;
  return n;
}

}  // namespace

TEST(HttpServer, RoutesByMethodAndExactPathOrPrefix) {
  Service s;
  Client c(s.port);
  ASSERT_TRUE(c.connected());
  // One keep-alive connection for all of these.
  Reply r = c.exchange(get("/api/state?x=1&y=%20"));
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.header("Content-Type"), "application/json");
  EXPECT_EQ(json::parse(r.body)["query"], "x=1&y=%20");  // raw, not decoded

  r = c.exchange(with_body("POST", "/api/missions", R"({"goal": [1, 2]})"));
  EXPECT_EQ(r.status, 201);
  EXPECT_EQ(json::parse(r.body)["body"], R"({"goal": [1, 2]})");
  EXPECT_EQ(json::parse(r.body)["type"], "application/json");

  r = c.exchange(with_body("PUT", "/api/obstacles", "[1,2,3]"));
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(json::parse(r.body)["put"], 7);
  r = c.exchange("DELETE /api/missions HTTP/1.1\r\nHost: t\r\n\r\n");
  EXPECT_EQ(r.status, 204);
  r = c.exchange(with_body("POST", "/api/estop", ""));
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(json::parse(r.body)["done"], "/api/estop");

  // Prefix routes: the longest matching prefix wins.
  EXPECT_EQ(c.exchange(get("/static/index.html")).body, "static /static/index.html");
  EXPECT_EQ(c.exchange(get("/static/js/app.js")).body, "js /static/js/app.js");

  r = c.exchange(get("/nope"));
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(r.error(), "no route for /nope");
  r = c.exchange(get("/api/statex"));  // exact means exact
  EXPECT_EQ(r.status, 404);

  r = c.exchange(with_body("POST", "/api/state", "{}"));
  EXPECT_EQ(r.status, 405);
  EXPECT_EQ(r.header("Allow"), "GET, HEAD");
  EXPECT_EQ(r.error(), "method POST not allowed on /api/state (allowed: GET, HEAD)");
  r = c.exchange(get("/api/missions"));
  EXPECT_EQ(r.status, 405);
  EXPECT_EQ(r.header("Allow"), "POST, DELETE");
  r = c.exchange(with_body("PATCH", "/api/state", "{}"));
  EXPECT_EQ(r.status, 405);
  r = c.exchange("OPTIONS /api/state HTTP/1.1\r\nHost: t\r\n\r\n");
  EXPECT_EQ(r.status, 405);

  // HEAD: the GET route's headers, no body.
  ASSERT_TRUE(c.send("HEAD /api/state HTTP/1.1\r\nHost: t\r\n\r\n"));
  ASSERT_TRUE(c.read_until([](const std::string& d) { return d.find("\r\n\r\n") != d.npos; }));
  EXPECT_EQ(c.data().substr(0, 15), "HTTP/1.1 200 OK");
  c.data().clear();
  EXPECT_EQ(c.exchange(get("/api/state")).status, 200);  // still in step after HEAD

  // Pipelined: two requests in one write, two answers in order.
  ASSERT_TRUE(c.send(get("/api/state?one") + with_body("POST", "/api/missions", "two")));
  EXPECT_EQ(json::parse(c.reply().body)["query"], "one");
  EXPECT_EQ(json::parse(c.reply().body)["body"], "two");
  EXPECT_EQ(s.server.stats().accepted, 1u);
}

TEST(HttpServer, RefusesBadRequestsWithJsonErrorsAndKeepsServing) {
  Service s;
  const auto fresh = [&](const std::string& request) {
    Client c(s.port);
    return c.exchange(request);
  };
  Reply r = fresh(with_body("POST", "/api/missions", std::string(100'000, 'x')));
  EXPECT_EQ(r.status, 413);
  EXPECT_EQ(r.error(), "request body of 100000 bytes exceeds the limit of 64 KiB");
  EXPECT_EQ(r.header("Connection"), "close");
  EXPECT_EQ(fresh(with_body("POST", "/api/missions", std::string(64 * 1024, 'x'))).status, 201);

  // Chunked bodies are counted while they are read.
  std::string chunked =
      "POST /api/missions HTTP/1.1\r\nHost: t\r\nTransfer-Encoding: chunked\r\n\r\n";
  for (int k = 0; k < 12; ++k) chunked += fmt::format("2000\r\n{}\r\n", std::string(8192, 'c'));
  chunked += "0\r\n\r\n";
  r = fresh(chunked);
  EXPECT_EQ(r.status, 413);
  EXPECT_EQ(r.error(), "request body exceeds 64 KiB");
  r = fresh(
      "POST /api/missions HTTP/1.1\r\nHost: t\r\nTransfer-Encoding: chunked\r\n\r\n"
      "3\r\nabc\r\n2\r\nde\r\n0\r\n\r\n");
  EXPECT_EQ(r.status, 201);
  EXPECT_EQ(json::parse(r.body)["body"], "abcde");

  r = fresh("POST /api/estop HTTP/1.1\r\nHost: t\r\n\r\n");
  EXPECT_EQ(r.status, 411);
  EXPECT_EQ(r.error(), "POST needs a Content-Length");
  EXPECT_EQ(fresh(with_body("GET", "/api/state", "{}")).error(), "GET requests take no body");
  EXPECT_EQ(fresh("POST /api/estop HTTP/1.1\r\nContent-Length: 1x\r\n\r\n").error(),
            "bad Content-Length: 1x");
  EXPECT_EQ(
      fresh("POST /api/estop HTTP/1.1\r\nContent-Length: 1\r\nContent-Length: 2\r\n\r\n").error(),
      "more than one Content-Length");
  EXPECT_EQ(fresh("POST /api/estop HTTP/1.1\r\nTransfer-Encoding: gzip\r\n\r\n").status, 501);
  EXPECT_EQ(fresh("TRACE / HTTP/1.1\r\n\r\n").status, 501);

  r = fresh("HELLO\r\n\r\n");
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(r.error(), "malformed request");
  EXPECT_EQ(fresh("GET / HTTP/9.9\r\n\r\n").status, 400);
  EXPECT_EQ(fresh(std::string("\x01\x02\xff garbage \r\n\r\n", 16)).status, 400);

  r = fresh(fmt::format("GET /api/state HTTP/1.1\r\nX-Big: {}\r\n\r\n", std::string(20'000, 'h')));
  EXPECT_EQ(r.status, 431);
  EXPECT_EQ(r.error(), "request line and headers exceed 16 KiB");
  r = fresh(get(fmt::format("/{}", std::string(3000, 'p'))));
  EXPECT_EQ(r.status, 414);
  EXPECT_EQ(r.error(), "path exceeds 2048 bytes");
  EXPECT_EQ(fresh(get(fmt::format("/{}", std::string(9000, 'p')))).status, 414);
  EXPECT_EQ(fresh(get(fmt::format("/{}", std::string(2040, 'p')))).status, 404);  // at the limit
  r = fresh(get("/%FF%FE%00x"));  // not UTF-8 in the echoed path: still JSON
  EXPECT_EQ(r.status, 404);
  EXPECT_TRUE(json::parse(r.body).contains("error"));

  EXPECT_EQ(fresh(get("/api/state")).status, 200);
}

TEST(HttpServer, HandlerExceptionsBecome500AndTheServerGoesOn) {
  Service s;
  Client c(s.port);
  Reply r = c.exchange(get("/throw"));
  EXPECT_EQ(r.status, 500);
  EXPECT_EQ(r.error(), "internal error: boom");
  r = c.exchange(get("/throw-int"));
  EXPECT_EQ(r.status, 500);
  EXPECT_EQ(r.error(), "internal error: unknown exception");
  r = c.exchange(get("/bad-status"));
  EXPECT_EQ(r.status, 500);
  EXPECT_EQ(r.error(), "handler answered invalid status 7");
  EXPECT_EQ(c.exchange(get("/api/state")).status, 200);
}

TEST(HttpServer, TheGetOnlyConstructorSeesEveryPathAndTheRawQuery) {
  io::HttpServer server([](const std::string& path, const std::string& query) {
    return io::HttpResponse{200, "text/plain", path + "|" + query};
  });
  const auto port = server.start("127.0.0.1", 0);
  ASSERT_TRUE(port) << port.error();
  Client c(*port);
  EXPECT_EQ(c.exchange(get("/data?body=53$5")).body, "/data|body=53$5");
  EXPECT_EQ(c.exchange(get("/data?markers")).body, "/data|markers");
  EXPECT_EQ(c.exchange(get("/")).body, "/|");
  EXPECT_EQ(c.exchange(with_body("POST", "/data", "{}")).status, 405);
}

TEST(HttpServer, HalfSentAndIdleConnectionsAreDropped) {
  io::HttpServerOptions o;
  o.read_timeout = 300ms;
  o.keep_alive_timeout = 400ms;
  Service s(o);
  Client idle(s.port), slow(s.port);
  const auto t0 = Clock::now();
  ASSERT_TRUE(slow.send("GET /api/state HTTP/1.1\r\nX-Trickle: "));
  bool closed = false;
  while (!closed && ms_since(t0) < 2000) {  // one more byte every 20 ms, never finished
    ASSERT_TRUE(slow.send("a") || ms_since(t0) > 250);
    closed = !slow.read_some(20ms);
  }
  const double slow_ms = ms_since(t0);
  EXPECT_TRUE(closed);
  EXPECT_GT(slow_ms, 250);
  EXPECT_LT(slow_ms, 1000);
  EXPECT_NE(slow.data().find("408 Request Timeout"), std::string::npos) << slow.data();
  EXPECT_NE(slow.data().find("request not complete within 300 ms"), std::string::npos);

  EXPECT_TRUE(idle.closed_within(1500ms));
  const double idle_ms = ms_since(t0);
  EXPECT_GT(idle_ms, 350);
  EXPECT_LT(idle_ms, 1500);

  // A slow start (the request line) also ends with 408.
  Client line(s.port);
  ASSERT_TRUE(line.send("GET /api/st"));
  EXPECT_TRUE(line.closed_within(1500ms));
  EXPECT_NE(line.data().find("408"), std::string::npos);
}

TEST(EventStream, ASlowClientGetsTheNewestMessageNotABacklog) {
  io::EventStream hub({4, 10s, 1000ms});
  auto slot = hub.acquire();
  ASSERT_TRUE(slot);
  std::mutex m;
  std::condition_variable cv;
  bool release = false;
  std::vector<std::string> got;
  std::thread client([&] {
    hub.serve(*slot, [&](std::string_view d) {
      std::unique_lock<std::mutex> lock(m);
      got.emplace_back(d);
      cv.notify_all();
      if (got.size() == 2) cv.wait(lock, [&] { return release; });  // stuck on the first event
      return true;
    });
  });
  {
    std::unique_lock<std::mutex> lock(m);
    ASSERT_TRUE(cv.wait_for(lock, 2s, [&] { return got.size() == 1; }));  // the preamble
  }
  EXPECT_EQ(got[0], "retry: 1000\n: connected\n\n");
  hub.publish("first");
  {
    std::unique_lock<std::mutex> lock(m);
    ASSERT_TRUE(cv.wait_for(lock, 2s, [&] { return got.size() == 2; }));
  }
  const auto t0 = Clock::now();
  for (int k = 2; k <= 1000; ++k) hub.publish(fmt::format("line {}\nnext", k));
  EXPECT_LT(ms_since(t0), 200);  // never waits for the stuck client
  {
    std::lock_guard<std::mutex> lock(m);
    release = true;
  }
  cv.notify_all();
  {
    std::unique_lock<std::mutex> lock(m);
    ASSERT_TRUE(cv.wait_for(lock, 2s, [&] { return got.size() == 3; }));
  }
  hub.close();
  client.join();
  EXPECT_EQ(got[1], "id: 1\ndata: first\n\n");
  EXPECT_EQ(got[2], "id: 1000\ndata: line 1000\ndata: next\n\n");  // 2..999 skipped
  EXPECT_EQ(got.size(), 3u);
  EXPECT_EQ(hub.published(), 1000u);
  slot.reset();
  EXPECT_EQ(hub.open_streams(), 0u);
  EXPECT_FALSE(hub.acquire());  // closed
}

TEST(HttpServer, EventStreamsAreCappedHeartbeatAndDropDeadClients) {
  Service s({}, {3, 50ms, 500ms});
  s.events->publish("{\"t\": 0}");
  std::vector<std::unique_ptr<Client>> streams;
  for (int k = 0; k < 3; ++k) {
    streams.push_back(std::make_unique<Client>(s.port));
    ASSERT_TRUE(open_stream(*streams.back()));
  }
  Client& first = *streams[0];
  EXPECT_NE(first.data().find("Content-Type: text/event-stream"), std::string::npos);
  EXPECT_NE(first.data().find("Cache-Control: no-cache"), std::string::npos);
  EXPECT_NE(first.data().find("retry: 500"), std::string::npos);
  // The newest state right away, then heartbeats in silence.
  EXPECT_TRUE(
      first.read_until([](const std::string& d) { return d.find("data: {\"t\": 0}") != d.npos; }));
  EXPECT_TRUE(
      first.read_until([](const std::string& d) { return d.find(": heartbeat") != d.npos; }));

  Client extra(s.port);
  Reply r = extra.exchange(get("/api/events"));
  EXPECT_EQ(r.status, 503);
  EXPECT_EQ(r.error(), "too many event streams: 3 open");
  EXPECT_EQ(s.events->open_streams(), 3u);

  Client wrong(s.port);
  EXPECT_EQ(wrong.exchange(with_body("POST", "/api/events", "{}")).status, 405);

  s.events->publish("a\nb");
  for (auto& c : streams)
    EXPECT_TRUE(c->read_until(
        [](const std::string& d) { return d.find("data: a\ndata: b\n\n") != d.npos; }));

  streams.erase(streams.begin());  // a client goes away: found by the next heartbeat
  EXPECT_TRUE(eventually([&] { return s.events->open_streams() == 2; }, 1000ms));
  Client again(s.port);
  EXPECT_TRUE(open_stream(again));
}

TEST(HttpServer, AStreamThatStopsReadingIsDroppedAndNeverSlowsThePublisher) {
  io::HttpServerOptions o;
  o.write_timeout = 200ms;
  Service s(o);
  Client stuck(s.port);
  ASSERT_TRUE(open_stream(stuck));  // and then never reads again
  const std::string big(256 * 1024, 's');
  double worst_publish_ms = 0;
  const auto t0 = Clock::now();
  while (s.events->open_streams() > 0 && ms_since(t0) < 3000) {
    const auto p0 = Clock::now();
    s.events->publish(big);
    worst_publish_ms = std::max(worst_publish_ms, ms_since(p0));
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(s.events->open_streams(), 0u) << "the stuck stream is still open";
  EXPECT_LT(ms_since(t0), 3000);
  EXPECT_LT(worst_publish_ms, 20.0);
  Client fresh(s.port);  // the place is free again
  EXPECT_TRUE(open_stream(fresh));
}

TEST(HttpServer, FiftyStreamsEachReceiveEventsAtTwentyHertz) {
  Service s;
  std::vector<std::unique_ptr<Client>> streams;
  for (int k = 0; k < 50; ++k) {
    streams.push_back(std::make_unique<Client>(s.port));
    ASSERT_TRUE(open_stream(*streams.back())) << k;
    streams.back()->data().clear();
  }
  EXPECT_EQ(s.events->open_streams(), 50u);
  // Publish at 50 Hz for 1 s; every client counts what it receives.
  const auto t0 = Clock::now();
  std::thread publisher([&] {
    for (int k = 1; k <= 50; ++k) {
      s.events->publish(json{{"seq", k}, {"pose", {1.0, 2.0, 0.5}}}.dump());
      std::this_thread::sleep_until(t0 + k * 20ms);
    }
  });
  std::vector<pollfd> fds;
  for (auto& c : streams) fds.push_back({c->fd(), POLLIN, 0});
  while (ms_since(t0) < 1100) {
    if (::poll(fds.data(), fds.size(), 20) <= 0) continue;
    for (std::size_t i = 0; i < fds.size(); ++i)
      if (fds[i].revents) streams[i]->read_some(0ms);
  }
  publisher.join();
  const double seconds = ms_since(t0) / 1000.0;
  std::size_t least = 1000;
  for (auto& c : streams) least = std::min(least, count(c->data(), "data: {\"pose\""));
  RecordProperty("least_events_per_stream", static_cast<int>(least));
  EXPECT_GE(static_cast<double>(least) / seconds, 20.0)
      << least << " events in " << seconds << " s";
}

TEST(HttpServer, ControlRequestsStayFastWithStreamsIdleAndSlowlorisConnections) {
  Service s;
  std::vector<std::unique_ptr<Client>> streams, idle, slow;
  for (int k = 0; k < 50; ++k) {
    streams.push_back(std::make_unique<Client>(s.port));
    ASSERT_TRUE(open_stream(*streams.back()));
  }
  for (int k = 0; k < 12; ++k) {  // keep-alive connections idle after one request
    idle.push_back(std::make_unique<Client>(s.port));
    ASSERT_EQ(idle.back()->exchange(get("/api/state")).status, 200);
  }
  for (int k = 0; k < 10; ++k) {
    slow.push_back(std::make_unique<Client>(s.port));
    ASSERT_TRUE(slow.back()->send("POST /api/estop HTTP/1.1\r\nHost: t\r\nX-Slow: "));
  }
  EXPECT_TRUE(eventually([&] { return s.server.stats().connections == 72; }));

  std::atomic<bool> done{false};
  std::thread load([&] {  // 50 Hz state pushes, slowloris bytes every 20 ms
    for (int k = 0; !done; ++k) {
      s.events->publish(json{{"seq", k}}.dump());
      for (auto& c : slow) c->send("x");
      for (auto& c : streams) c->read_some(0ms);  // keep the streams' windows open
      std::this_thread::sleep_for(20ms);
    }
  });
  std::vector<double> times;
  for (int k = 0; k < 20; ++k) {  // a new connection each, as a browser's click would
    const auto t0 = Clock::now();
    Client c(s.port);
    const Reply r = c.exchange(with_body("POST", "/api/estop", "{}"));
    times.push_back(ms_since(t0));
    EXPECT_EQ(r.status, 200);
    std::this_thread::sleep_for(10ms);
  }
  done = true;
  load.join();
  const double worst = *std::max_element(times.begin(), times.end());
  RecordProperty("estop_max_us", static_cast<int>(worst * 1000));
  EXPECT_LT(worst, 50.0) << "slowest of 20 control requests under load, ms";
  EXPECT_EQ(s.server.stats().rejected, 0u);
  for (auto& c : slow) EXPECT_EQ(c->data().find("HTTP/1.1"), std::string::npos);  // still pending

  const auto t0 = Clock::now();
  s.server.stop();  // with 50 streams, 12 idle and 10 half-sent connections open
  const double stop_ms = ms_since(t0);
  RecordProperty("stop_ms", static_cast<int>(stop_ms));
  EXPECT_LT(stop_ms, 1000.0);
  for (auto& c : streams) EXPECT_TRUE(c->closed_within(1000ms));
}

TEST(HttpServer, StopReturnsPromptlyWithOpenStreams) {
  Service s({}, {64, 10s, 1000ms});  // no heartbeat within the test
  std::vector<std::unique_ptr<Client>> clients;
  for (int k = 0; k < 10; ++k) {
    clients.push_back(std::make_unique<Client>(s.port));
    ASSERT_TRUE(open_stream(*clients.back()));
  }
  for (int k = 0; k < 5; ++k) {
    clients.push_back(std::make_unique<Client>(s.port));
    ASSERT_TRUE(clients.back()->send("GET /api/state HTTP/1.1\r\nX-Half: "));
  }
  EXPECT_TRUE(eventually([&] { return s.server.stats().connections == 15; }));
  const auto t0 = Clock::now();
  s.server.stop();
  EXPECT_LT(ms_since(t0), 1000.0);
  EXPECT_EQ(s.server.stats().threads, 0u);
  for (auto& c : clients) EXPECT_TRUE(c->closed_within(500ms));
  s.server.stop();  // idempotent
}

TEST(HttpServer, KeepAliveRequestsTakeMillisecondsNotDelayedAcks) {
  Service s;
  httplib::Client client("127.0.0.1", s.port);
  client.set_keep_alive(true);
  client.set_read_timeout(2, 0);
  const auto t0 = Clock::now();
  for (int k = 0; k < 200; ++k) {
    const auto r = client.Get("/api/state");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200);
  }
  const double mean = ms_since(t0) / 200;
  RecordProperty("keep_alive_get_mean_us", static_cast<int>(mean * 1000));
  EXPECT_LT(mean, 5.0);
  EXPECT_EQ(s.server.stats().accepted, 1u);  // all on one connection
}

TEST(HttpServer, WorkersGrowOnDemandShrinkWhenIdleAndConnectionsAreCapped) {
  io::HttpServerOptions o;
  o.max_connections = 8;
  o.worker_idle_timeout = 100ms;
  Service s(o);
  {
    std::vector<std::unique_ptr<Client>> held;
    for (int k = 0; k < 8; ++k) held.push_back(std::make_unique<Client>(s.port));
    EXPECT_TRUE(eventually([&] { return s.server.stats().connections == 8; }));
    EXPECT_EQ(s.server.stats().threads, 8u);
    Client over(s.port);
    const Reply r = over.reply();
    EXPECT_EQ(r.status, 503);
    EXPECT_EQ(r.error(), "server busy: 8 connections open");
    EXPECT_EQ(s.server.stats().rejected, 1u);
  }
  EXPECT_TRUE(eventually([&] { return s.server.stats().threads == 0; }));
  Client c(s.port);
  EXPECT_EQ(c.exchange(get("/api/state")).status, 200);
}
