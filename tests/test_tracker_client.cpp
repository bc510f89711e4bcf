// TrackerClient and TrackerPoller against real HTTP servers on 127.0.0.1
// (cpp-httplib, free ports): typed errors, latency of keep-alive requests, a
// slow tracker that must hold nobody but the poller.
#include <gtest/gtest.h>
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <fmt/format.h>

#include "io/tracker_client.hpp"

using namespace mecanum;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

/// A tracker stand-in: routes `/data?body=...` by the DIST value to canned answers.
class FakeTracker {
 public:
  explicit FakeTracker(httplib::Server::Handler handler, bool nodelay = false) {
    server_.set_keep_alive_max_count(1000);  // one connection for the latency test
    server_.set_tcp_nodelay(nodelay);
    server_.Get("/data", std::move(handler));
    port_ = server_.bind_to_any_port("127.0.0.1");
    // bind_to_any_port already listens: connections queue until the loop accepts them.
    thread_ = std::thread([this] { server_.listen_after_bind(); });
  }
  ~FakeTracker() {
    server_.stop();
    thread_.join();
  }
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] std::string url() const { return fmt::format("http://127.0.0.1:{}", port_); }

 private:
  httplib::Server server_;
  int port_ = -1;
  std::thread thread_;
};

const char* kGoodBody = R"({"t": 1.0, "x": 12.5, "y": -3.0, "phi": 0.25, "dist": 53.0})";

/// Answers by the body distance asked for, one case per distance.
void answer(const httplib::Request& req, httplib::Response& res) {
  const std::string d = req.get_param_value("body");
  if (d == "1") {
    res.status = 500;
    res.set_content("<html>Internal Server Error</html>", "text/html");
  } else if (d == "2") {
    res.status = 503;
    res.set_content(R"({"error": "camera restarting"})", "application/json");
  } else if (d == "3") {
    res.set_content("<html>not json</html>", "text/html");  // 200
  } else if (d == "4") {
    res.set_content(R"({"x": 1, "y": "two", "phi": 0})", "application/json");
  } else if (d == "5") {
    res.set_content("[1, 2, 3]", "application/json");
  } else if (d == "6") {
    res.set_content(R"({"x": 1e300, "y": 0, "phi": 0})", "application/json");
  } else if (d == "7") {
    res.set_content(std::string(1 << 20, '{'), "application/json");  // 1 MiB
  } else if (d == "8") {
    res.status = 404;
    res.set_content(R"({"error": "no body with marker distance 8 mm"})", "application/json");
  } else if (d == "9") {
    std::this_thread::sleep_for(150ms);  // a slow tracker
    res.set_content(kGoodBody, "application/json");
  } else {
    res.set_content(kGoodBody, "application/json");
  }
}

std::unique_ptr<io::TrackerClient> client_for(const FakeTracker& t,
                                              std::chrono::milliseconds timeout = 200ms) {
  auto c = io::TrackerClient::connect(t.url(), timeout);
  EXPECT_TRUE(c) << c.error();
  return std::move(c).take();
}

}  // namespace

TEST(TrackerClient, TypedErrorsForEveryKindOfBadAnswer) {
  FakeTracker tracker(answer);
  auto client = client_for(tracker);
  const auto good = client->body(53);
  ASSERT_TRUE(good) << good.error();
  EXPECT_EQ(good->pose, (Pose2{12.5, -3.0, 0.25}));
  EXPECT_EQ(good->dist, 53.0);
  EXPECT_EQ(good->t_server, 1.0);

  struct Case {
    double dist;
    io::TrackerError kind;
    const char* says;
  };
  for (const Case& c : {Case{1, io::TrackerError::kHttpStatus, "HTTP 500"},
                        Case{2, io::TrackerError::kHttpStatus, "camera restarting"},
                        Case{3, io::TrackerError::kGarbage, "not JSON"},
                        Case{4, io::TrackerError::kGarbage, "garbage"},
                        Case{5, io::TrackerError::kGarbage, "garbage"},
                        Case{6, io::TrackerError::kGarbage, "garbage"},
                        Case{7, io::TrackerError::kGarbage, "more than 65536 bytes"},
                        Case{8, io::TrackerError::kNotFound, "no body with marker distance 8"}}) {
    const auto r = client->body(c.dist);
    ASSERT_FALSE(r) << c.dist;
    EXPECT_EQ(r.kind(), c.kind) << c.dist << ": " << r.error();
    EXPECT_NE(r.error().find(c.says), std::string::npos) << r.error();
  }
  // 5xx is server trouble the estimator bridges like a dropout; garbage is not.
  EXPECT_TRUE(io::is_dropout(io::TrackerError::kHttpStatus));
  EXPECT_TRUE(io::is_dropout(io::TrackerError::kNotFound));
  EXPECT_FALSE(io::is_dropout(io::TrackerError::kGarbage));
  // After all that the connection still serves good answers.
  EXPECT_TRUE(client->body(53));
}

TEST(TrackerClient, SlowAnswerTimesOutOrArrivesWithinTheTimeout) {
  FakeTracker tracker(answer);
  auto impatient = client_for(tracker, 100ms);
  const auto t0 = Clock::now();
  const auto r = impatient->body(9);
  const auto waited = Clock::now() - t0;
  ASSERT_FALSE(r);
  EXPECT_EQ(r.kind(), io::TrackerError::kTimeout) << r.error();
  // The kind says the timeout cut it; the bound leaves room for a loaded machine.
  EXPECT_LT(waited, 500ms);
  auto patient = client_for(tracker, 500ms);
  const auto slow = patient->body(9);
  ASSERT_TRUE(slow) << slow.error();
  EXPECT_GE(slow->round_trip_ms, 150.0);
}

TEST(TrackerClient, NobodyListeningIsUnreachable) {
  auto c = io::TrackerClient::connect("http://127.0.0.1:1", 100ms);  // port 1: nobody
  ASSERT_TRUE(c);
  const auto r = (*c)->body(53);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.kind(), io::TrackerError::kUnreachable) << r.error();
  EXPECT_EQ(io::TrackerClient::connect("ftp://x").kind(), io::TrackerError::kBadUrl);
}

namespace {
/// Mean time of 200 sequential requests, ms.
double mean_request_ms(io::TrackerClient& client) {
  EXPECT_TRUE(client.body(53));  // connect first
  const int n = 200;
  const auto t0 = Clock::now();
  for (int i = 0; i < n; ++i)
    if (!client.body(53)) return 1e9;
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / n;
}
}  // namespace

TEST(TrackerClient, RequestsTakeMillisecondsNotDelayedAcks) {
  // cpp-httplib's server writes header and body separately and, by default,
  // without TCP_NODELAY: on a kept-alive connection its body waits for the
  // client's delayed ACK (about 44 ms). The default client opens a fresh
  // connection per request and is fast against such a server ...
  FakeTracker nagle(answer, false);
  auto client = client_for(nagle);
  EXPECT_LT(mean_request_ms(*client), 5.0);
  // ... and with keep-alive against a server that sends at once.
  FakeTracker prompt(answer, true);
  io::TrackerClientOptions keep;
  keep.keep_alive = true;
  auto kept = io::TrackerClient::connect(prompt.url(), keep);
  ASSERT_TRUE(kept);
  EXPECT_LT(mean_request_ms(**kept), 5.0);
}

TEST(TrackerPoller, SlowTrackerHoldsOnlyThePollerAndStopIsPrompt) {
  std::atomic<int> started{0};
  FakeTracker tracker([&](const httplib::Request& req, httplib::Response& res) {
    ++started;
    std::this_thread::sleep_for(150ms);
    (void)req;
    res.set_content(kGoodBody, "application/json");
  });
  const auto t0 = Clock::now();
  auto clock = [t0] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  auto poller =
      std::make_unique<io::TrackerPoller>(client_for(tracker, 500ms), 53, 0, 100.0, clock);
  // While the poller waits for its answers, latest() answers at once every time.
  double worst_ms = 0;
  bool got = false;
  for (const auto end = Clock::now() + 2s; !got && Clock::now() < end;) {
    const auto a = Clock::now();
    const auto s = poller->latest();
    worst_ms =
        std::max(worst_ms, std::chrono::duration<double, std::milli>(Clock::now() - a).count());
    got = s && s->body;
    if (!got) std::this_thread::yield();
  }
  ASSERT_TRUE(got);
  EXPECT_LT(worst_ms, 20.0);  // far from the 150 ms a network wait would take
  const auto s = poller->latest();
  EXPECT_GE(s->t_receive, 0.15);  // the first answer really took 150 ms
  // Stop in the middle of a slow request: bounded by the interrupt, not by the tracker.
  const int before = started;
  for (const auto end = Clock::now() + 2s; started == before && Clock::now() < end;)
    std::this_thread::yield();
  ASSERT_GT(started, before);
  const auto a = Clock::now();
  poller->stop();
  EXPECT_LT(Clock::now() - a, 100ms);  // the answer would take 150 ms
  poller.reset();
}

TEST(TrackerPoller, SamplesCarryTheTypedError) {
  FakeTracker tracker(answer);
  const auto t0 = Clock::now();
  auto clock = [t0] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  for (const auto& [dist, kind] :
       {std::pair{1.0, io::TrackerError::kHttpStatus}, std::pair{3.0, io::TrackerError::kGarbage},
        std::pair{8.0, io::TrackerError::kNotFound}}) {
    io::TrackerPoller poller(client_for(tracker), dist, 0, 100.0, clock);
    std::optional<io::TrackerPoller::Sample> s;
    for (const auto end = Clock::now() + 2s; !s && Clock::now() < end;) {
      s = poller.latest();
      if (!s) std::this_thread::yield();
    }
    ASSERT_TRUE(s) << dist;
    EXPECT_FALSE(s->body);
    ASSERT_TRUE(s->error_kind) << s->error;
    EXPECT_EQ(*s->error_kind, kind) << s->error;
    EXPECT_FALSE(s->error.empty());
  }
}
