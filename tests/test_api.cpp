// The HTTP control API over real loopback sockets, on a service driving the
// simulated lab at 20x real time: the JSON contract, refusals that change
// nothing, the event stream, and control requests answered promptly while
// many event streams are open.
#include <gtest/gtest.h>
#include <httplib.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "api/api_server.hpp"
#include "service_rig.hpp"
#include "sweep.hpp"

using namespace mecanum;
using namespace mecanum::testing;
using nlohmann::json;

namespace {

class ApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = load_test_scene("demo-hall");
    rig_ = std::make_unique<ServiceRig>(scene_, 1, false, 20.0);
    rig_->start();
    api_ = std::make_unique<api::ApiServer>(rig_->svc());
    auto port = api_->start("127.0.0.1", 0);
    ASSERT_TRUE(port) << port.error();
    port_ = *port;
  }
  void TearDown() override {
    api_->stop();
    rig_.reset();
  }
  httplib::Client client() {
    httplib::Client c("127.0.0.1", port_);
    c.set_connection_timeout(2);
    c.set_read_timeout(5);
    return c;
  }
  json get_state() {
    auto c = client();
    auto r = c.Get("/api/state");
    EXPECT_TRUE(r && r->status == 200);
    return r ? json::parse(r->body) : json();
  }
  std::pair<int, json> post(const std::string& path, const std::string& body) {
    auto c = client();
    auto r = c.Post(path.c_str(), body, "application/json");
    if (!r) return {0, json()};
    return {r->status, json::parse(r->body, nullptr, false)};
  }

  Scene scene_;
  std::unique_ptr<ServiceRig> rig_;
  std::unique_ptr<api::ApiServer> api_;
  int port_ = 0;
};

}  // namespace

TEST_F(ApiTest, StateHasTheDocumentedShape) {
  const json s = get_state();
  for (const char* k : {"t", "mode", "pose", "velocity", "mission", "path", "firmware", "tracker",
                        "errors", "truth"})
    EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_EQ(s["mode"], "idle");
  EXPECT_TRUE(s["mission"].is_null());
  EXPECT_TRUE(s["firmware"]["link_ok"].get<bool>());
  EXPECT_NEAR(s["pose"]["x"].get<double>(), scene_.start.x, 10.0);
  EXPECT_NEAR(s["truth"]["y"].get<double>(), scene_.start.y, 1.0);
}

TEST_F(ApiTest, MissionPauseResumeCancelEstopUnlock) {
  auto [st, m] = post("/api/missions", R"({"goal": {"x": 1500, "y": -1100, "phi": 1.5708}})");
  ASSERT_EQ(st, 201) << m.dump();
  const auto id = m["id"].get<std::uint64_t>();
  ASSERT_TRUE(rig_->wait_for([](const service::ServiceState& s) { return s.speed > 100; }, 20));
  EXPECT_EQ(get_state()["mission"]["id"], id);
  EXPECT_EQ(post("/api/pause", "").first, 200);
  EXPECT_EQ(get_state()["mode"], "paused");
  EXPECT_EQ(post("/api/pause", "").first, 409);  // not moving any more
  EXPECT_EQ(post("/api/resume", "{}").first, 200);
  EXPECT_EQ(post("/api/cancel", "").first, 200);
  EXPECT_EQ(get_state()["mission"]["status"], "cancelled");
  auto [es, e] = post("/api/estop", "");
  EXPECT_EQ(es, 200);
  EXPECT_EQ(e["mode"], "estop");
  auto [rs, r] = post("/api/missions", R"({"goal": {"x": 0, "y": 1200, "phi": 0}})");
  EXPECT_EQ(rs, 409);
  EXPECT_NE(r["error"].get<std::string>().find("unlock"), std::string::npos);
  ASSERT_TRUE(rig_->wait_for(
      [](const service::ServiceState& s) { return s.firmware.state == "Alarm"; }, 2));
  EXPECT_EQ(post("/api/unlock", "").first, 200);
  auto [s2, m2] = post("/api/missions", R"({"goal": {"x": -1600, "y": 1100, "phi": 0}})");
  EXPECT_EQ(s2, 201) << m2.dump();
}

TEST_F(ApiTest, BadRequestsGet4xxNamingTheFieldAndChangeNothing) {
  auto [st, m] = post("/api/missions", R"({"goal": {"x": 1500, "y": -1100, "phi": 1.5708}})");
  ASSERT_EQ(st, 201);
  ASSERT_TRUE(rig_->wait_for([](const service::ServiceState& s) { return s.speed > 100; }, 20));
  const struct {
    const char* path;
    const char* body;
    int status;
    const char* field;
  } cases[] = {
      {"/api/missions", "{", 400, "body"},
      {"/api/missions", "[1, 2]", 400, "body"},
      {"/api/missions", R"({"goal": {"x": 1, "y": 2, "phi": 0}, "speed": 3})", 400, "speed"},
      {"/api/missions", R"({"goal": {"x": 1, "y": 2, "phi": 0, "z": 1}})", 400, "goal.z"},
      {"/api/missions", R"({"goal": {"x": 1, "y": 2}})", 400, "goal.phi"},
      {"/api/missions", R"({"goal": {"x": "1", "y": 2, "phi": 0}})", 400, "goal.x"},
      {"/api/missions", R"({"goal": {"x": 1e999, "y": 2, "phi": 0}})", 400, "body"},
      {"/api/missions", R"({"goal": {"x": NaN, "y": 2, "phi": 0}})", 400, "body"},
      {"/api/missions", R"({"goal": {"x": 0, "y": 1200, "phi": 0}, "via": [[1, 2, 3]]})", 400,
       "via[0]"},
      {"/api/missions", R"({"goal": {"x": 9000, "y": 0, "phi": 0}})", 422, "goal"},
      {"/api/missions", R"({"goal": {"x": -100, "y": -500, "phi": 0}})", 422, "goal"},
      {"/api/missions", R"({"goal": {"x": 0, "y": 1200, "phi": 0}, "via": [[1000, -200]]})", 422,
       "via[0]"},
      {"/api/pause", R"({"now": true})", 400, "body"},
      {"/api/resume", "", 409, nullptr},
  };
  for (const auto& c : cases) {
    auto [status, body] = post(c.path, c.body);
    EXPECT_EQ(status, c.status) << c.path << " " << c.body << " -> " << body.dump();
    ASSERT_TRUE(body.is_object()) << c.body;
    EXPECT_TRUE(body.contains("error")) << c.body;
    if (c.field) {
      EXPECT_EQ(body.value("field", ""), c.field) << c.body << " -> " << body.dump();
    }
    const json s = get_state();
    EXPECT_EQ(s["mode"], "moving") << c.body;
    EXPECT_EQ(s["mission"]["id"], m["id"]) << c.body;
  }
  auto c = client();
  auto r = c.Get("/api/nothing");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
  r = c.Delete("/api/missions");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 405);
}

TEST_F(ApiTest, EventStreamPushesTheStateAtLeast20TimesASecond) {
  std::atomic<int> events{0};
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    auto c = client();
    c.Get("/api/events", [&](const char* data, size_t n) {
      const std::string chunk(data, n);
      for (std::size_t p = 0; (p = chunk.find("data: {", p)) != std::string::npos; ++p) ++events;
      return !stop;
    });
  });
  ASSERT_TRUE(rig_->wait_for([&](const service::ServiceState&) { return events > 0; }, 60));
  const int before = events;
  std::this_thread::sleep_for(std::chrono::seconds(1));  // measuring a rate over wall time
  const int per_second = events - before;
  stop = true;
  post("/api/estop", "");  // a last event wakes the reader
  api_->stop();
  reader.join();
  EXPECT_GE(per_second, 20);
}

TEST_F(ApiTest, EstopIsAnsweredQuicklyWith50OpenEventStreams) {
  std::atomic<bool> stop{false};
  std::atomic<int> connected{0};
  std::vector<std::thread> readers;
  for (int i = 0; i < 50; ++i)
    readers.emplace_back([&] {
      auto c = client();
      bool first = true;
      c.Get("/api/events", [&](const char*, size_t) {
        if (first) ++connected;
        first = false;
        return !stop;
      });
    });
  ASSERT_TRUE(rig_->wait_for([&](const service::ServiceState&) { return connected == 50; }, 200));
  auto [st, m] = post("/api/missions", R"({"goal": {"x": 1500, "y": -1100, "phi": 1.5708}})");
  ASSERT_EQ(st, 201);
  ASSERT_TRUE(rig_->wait_for([](const service::ServiceState& s) { return s.speed > 100; }, 20));
  const auto t0 = std::chrono::steady_clock::now();
  auto [es, e] = post("/api/estop", "");
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(es, 200);
  EXPECT_LE(ms, 50.0);
  stop = true;
  api_->stop();
  for (auto& t : readers) t.join();
}

// ---------------------------------------------------------------- the console's endpoints

namespace {
std::pair<int, json> put(httplib::Client& c, const std::string& path, const std::string& body) {
  auto r = c.Put(path.c_str(), body, "application/json");
  if (!r) return {0, json()};
  return {r->status, json::parse(r->body, nullptr, false)};
}
}  // namespace

TEST_F(ApiTest, ConsoleIsServedAtTheRootAndUnknownApiPathsStay404Json) {
  auto c = client();
  auto r = c.Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->get_header_value("Content-Type").find("text/html"), std::string::npos);
  EXPECT_NE(r->body.find("console.js"), std::string::npos);
  r = c.Get("/console.js");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("EventSource"), std::string::npos);
  r = c.Get("/api/nothing/else");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
  EXPECT_TRUE(json::parse(r->body).contains("error"));
  r = c.Get("/no-such-file.js");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
}

TEST_F(ApiTest, SceneHasWhatTheMapNeeds) {
  auto c = client();
  auto r = c.Get("/api/scene");
  ASSERT_TRUE(r && r->status == 200);
  const json s = json::parse(r->body);
  EXPECT_EQ(s["vehicle_radius"], 275.0);
  EXPECT_EQ(s["safety_margin"], 40.0);
  EXPECT_EQ(s["obstacles"].size(), scene_.obstacles.size());
  EXPECT_EQ(s["workspace"]["xmax"], 2000.0);
  EXPECT_EQ(s["limits"]["v"], 200.0);
  EXPECT_TRUE(s["virtual_obstacles"].empty());
}

TEST_F(ApiTest, BadObstacleListsGet4xxNamingTheFieldAndChangeNothing) {
  auto c = client();
  ASSERT_EQ(
      put(c, "/api/obstacles", R"([{"type": "circle", "x": 1000, "y": 1200, "r": 100}])").first,
      200);
  const struct {
    const char* body;
    int status;
    const char* field;
  } cases[] = {
      {"{", 400, "body"},
      {"42", 400, "obstacles"},
      {R"([{"type": "square", "x": 0, "y": 0}])", 400, "obstacles[0].type"},
      {R"([{"type": "circle", "x": 0, "y": 0}])", 400, "obstacles[0].r"},
      {R"([{"type": "circle", "x": 0, "y": 0, "r": "5"}])", 400, "obstacles[0].r"},
      {R"([{"type": "circle", "x": 0, "y": 0, "r": 5, "h": 1}])", 400, "obstacles[0].h"},
      {R"([{"type": "polygon", "points": [[0, 0], [1, 1]]}])", 400, "obstacles[0].points"},
      {R"([{"type": "polygon", "points": [[0, 0], [1, 1], [2]]}])", 400, "obstacles[0].points[2]"},
      {R"([{"type": "circle", "x": 0, "y": 0, "r": -5}])", 422, "obstacles[0].r"},
      {R"([{"type": "circle", "x": 9000, "y": 0, "r": 5}])", 422, "obstacles[0]"},
      {R"([{"type": "polygon", "points": [[0, 0], [100, 100], [100, 0], [0, 100]]}])", 422,
       "obstacles[0].points"},
      {R"([{"type": "circle", "x": -1600, "y": -1100, "r": 10}])", 422, "obstacles[0]"},
  };
  for (const auto& k : cases) {
    auto [status, body] = put(c, "/api/obstacles", k.body);
    EXPECT_EQ(status, k.status) << k.body << " -> " << body.dump();
    ASSERT_TRUE(body.is_object()) << k.body;
    EXPECT_EQ(body.value("field", ""), k.field) << k.body << " -> " << body.dump();
    auto r = c.Get("/api/obstacles");
    ASSERT_TRUE(r);
    EXPECT_EQ(json::parse(r->body)["obstacles"].size(), 1u) << k.body;
  }
  std::string many = "[";
  for (int i = 0; i < 65; ++i)
    many += std::string(i ? "," : "") + R"({"type": "circle", "x": 0, "y": 1200, "r": 5})";
  EXPECT_EQ(put(c, "/api/obstacles", many + "]").first, 400);
}

TEST_F(ApiTest, ObstacleAcrossThePathIsAvoidedAndSavedWithTheScene) {
  // Straight up the left side of the hall; a box is put across it while driving.
  auto [st, m] = post("/api/missions", R"({"goal": {"x": -1600, "y": 1100, "phi": 0}})");
  ASSERT_EQ(st, 201) << m.dump();
  const auto id = m["id"].get<std::uint64_t>();
  ASSERT_TRUE(rig_->wait_for([](const service::ServiceState& s) { return s.speed > 100; }, 20));
  auto c = client();
  const Vec2 lo{-2000, 100}, hi{-1400, 300};
  auto [ps, pb] = put(c, "/api/obstacles",
                      R"({"obstacles": [{"type": "polygon", "points": [[-2000, 100], [-1400, 100],
                          [-1400, 300], [-2000, 300]]}]})");
  ASSERT_EQ(ps, 200) << pb.dump();
  const service::MissionInfo end = rig_->wait_mission(id, 120);
  EXPECT_EQ(end.status, service::MissionStatus::kReached) << end.end_reason;
  EXPECT_GE(end.replans, 1);
  double least = 1e9;
  for (const auto& s : rig_->truth()) {
    const double dx = std::max({lo.x - s.pose.x, 0.0, s.pose.x - hi.x});
    const double dy = std::max({lo.y - s.pose.y, 0.0, s.pose.y - hi.y});
    least = std::min(least, std::hypot(dx, dy) - scene_.vehicle_radius);
  }
  EXPECT_GT(least, 0.0) << "the true vehicle touched the virtual obstacle";
  auto r = c.Get("/api/scene.yaml");
  ASSERT_TRUE(r && r->status == 200);
  auto saved = parse_scene(r->body, "saved");
  ASSERT_TRUE(saved) << saved.error();
  EXPECT_EQ(saved->obstacles.size(), scene_.obstacles.size() + 1);
  EXPECT_EQ(saved->vehicle_radius, scene_.vehicle_radius);
  EXPECT_EQ(post("/api/scene/save", "").first, 409);  // no --scene-out given
}

TEST_F(ApiTest, ObstacleOnTheGoalEndsTheMissionWithANamedReasonAndAControlledStop) {
  auto [st, m] = post("/api/missions", R"({"goal": {"x": -1600, "y": 1100, "phi": 0}})");
  ASSERT_EQ(st, 201) << m.dump();
  const auto id = m["id"].get<std::uint64_t>();
  ASSERT_TRUE(rig_->wait_for([](const service::ServiceState& s) { return s.speed > 100; }, 20));
  auto c = client();
  // A ring of nothing to go round: the goal itself is covered.
  auto [ps, pb] =
      put(c, "/api/obstacles", R"([{"type": "circle", "x": -1600, "y": 1100, "r": 200}])");
  ASSERT_EQ(ps, 200) << pb.dump();
  const service::MissionInfo end = rig_->wait_mission(id, 60);
  EXPECT_EQ(end.status, service::MissionStatus::kFailed);
  EXPECT_NE(end.end_reason.find("failed: planning: no path to the goal"), std::string::npos)
      << end.end_reason;
  // A controlled stop (not a fault): at rest and idle, no errors latched.
  ASSERT_TRUE(rig_->wait_for(
      [](const service::ServiceState& s) { return s.mode == service::Mode::kIdle; }, 20));
  EXPECT_TRUE(rig_->state()->errors.empty());
  // A new mission to the covered goal is refused, naming it.
  auto [rs, r] = post("/api/missions", R"({"goal": {"x": -1600, "y": 1100, "phi": 0}})");
  EXPECT_EQ(rs, 422) << r.dump();
  EXPECT_EQ(r.value("field", ""), "goal");
  // Clearing the set makes it reachable again.
  EXPECT_EQ(put(c, "/api/obstacles", "[]").first, 200);
  EXPECT_EQ(post("/api/missions", R"({"goal": {"x": -1600, "y": 1100, "phi": 0}})").first, 201);
}

// The lab's engine plans on a worker thread: virtual obstacles swapped again
// and again while plans run there must never touch a space a planner is
// reading (each job keeps its snapshot; the ASan build checks the memory).
TEST(EngineWorkerThread, VirtualObstaclesChangeWhilePlansRunOnTheWorker) {
  const Scene scene = load_test_scene("demo-hall");
  sim::WorldConfig w;
  w.seed = 3;
  sim::SimBackend sim(scene, w, 1e9);
  service::MissionEngine engine(scene, service::EngineConfig{}, /*inline_planning=*/false);
  std::vector<Pose2> truth;
  auto tick = [&] {
    const std::atomic<bool> never{false};
    sim.wait_until(sim.now() + 0.01, never);
    service::TickInput in;
    in.t = sim.now();
    in.tracker = sim.tracker();
    in.link_bytes = sim.receive();
    sim.send(engine.tick(in));
    truth.push_back(sim.world().vehicle().pose());
    // The worker needs wall time to plan; the simulated clock would not wait.
    // While a plan is out, the clock runs at real time (a 10 ms tick takes
    // 10 ms), so the plan has the wall-time budget it has on the vehicle even
    // on a loaded machine under ASan (a fixed 0.3 ms per tick: "planning did
    // not finish in time" in one CI run, the handover missed four times).
    std::this_thread::sleep_for(std::chrono::microseconds(engine.planning() ? 10000 : 300));
  };
  for (int i = 0; i < 300 && !engine.ready(); ++i) tick();
  ASSERT_TRUE(engine.ready()) << engine.startup_status(sim.now());
  const auto m = engine.submit({{-1600, 1100, 0}, {}}, sim.now());
  ASSERT_TRUE(m.ok()) << m.message;
  // A pillar on the straight way up, then none, then the pillar again, ...
  const std::vector<Obstacle> pillar{CircleObstacle{{-1600, 0}, 150}}, none{};
  for (int k = 0; k < 200; ++k) {
    if (k % 10 == 0) {
      const auto r = engine.set_virtual_obstacles((k / 10) % 2 == 0 ? pillar : none, sim.now());
      ASSERT_TRUE(r.ok()) << r.message;
    }
    tick();
  }
  ASSERT_TRUE(engine.set_virtual_obstacles(pillar, sim.now()).ok());
  const std::size_t from = truth.size();
  for (int k = 0; k < 6000 && !(engine.state().mission && engine.state().mission->ended()); ++k)
    tick();
  const auto& end = *engine.state().mission;
  EXPECT_EQ(end.status, service::MissionStatus::kReached) << end.end_reason;
  EXPECT_GE(end.replans, 1);
  for (std::size_t i = from; i < truth.size(); ++i)
    ASSERT_GT((truth[i].position() - Vec2{-1600, 0}).norm(), 150 + scene.vehicle_radius)
        << "the true vehicle touched the virtual pillar at tick " << i;
}

namespace {

/// The committed seed bodies (tests/fuzz_seeds/api), mutated by byte flips, inserts, deletions,
/// truncation and splices, as libFuzzer's mutators do.
std::vector<std::string> api_seeds() {
  std::vector<std::string> seeds;
  for (const auto& e : std::filesystem::directory_iterator(std::string(MECANUM_SOURCE_DIR) +
                                                           "/tests/fuzz_seeds/api")) {
    std::ifstream in(e.path(), std::ios::binary);
    seeds.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return seeds;
}

std::string mutate(std::string s, std::mt19937_64& rng, const std::vector<std::string>& seeds) {
  static const std::string kBytes = "{}[]\",:0123456789.-+eE \\/nultrfa\x00\xff\n\r%";
  std::uniform_int_distribution<int> op(0, 5), count(1, 4);
  for (int k = count(rng); k > 0; --k) {
    std::uniform_int_distribution<std::size_t> at(0, s.size());
    std::uniform_int_distribution<std::size_t> byte(0, kBytes.size() - 1);
    const std::size_t i = at(rng);
    switch (op(rng)) {
      case 0:
        if (i < s.size()) s[i] = kBytes[byte(rng)];
        break;
      case 1:
        s.insert(i, 1, kBytes[byte(rng)]);
        break;
      case 2:
        if (i < s.size()) s.erase(i, 1 + i % 8);
        break;
      case 3:
        s.resize(i);
        break;
      case 4: {
        const std::string& other = seeds[i % seeds.size()];
        s = s.substr(0, i) + other.substr(std::min(other.size(), i));
        break;
      }
      default:
        if (i < s.size() && s[i] >= '0' && s[i] <= '9') s.insert(i, "99999999999999999999");
    }
  }
  return s;
}

/// One raw request over a fresh loopback connection: the first line of the answer, or "" when the
/// server closed without one. Bounded by a 5 s receive timeout.
std::string raw_exchange(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval tv{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::string answer;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
    (void)::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
    ::shutdown(fd, SHUT_WR);  // the request ends here: the server must answer or close
    char buf[512];
    for (ssize_t n;
         answer.find("\r\n") == std::string::npos && (n = ::recv(fd, buf, sizeof buf, 0)) > 0;)
      answer.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return answer.substr(0, answer.find("\r\n"));
}

}  // namespace

// Fuzzed requests to the real handlers over loopback, bounded (a few seconds): mutated JSON bodies
// on every body-taking endpoint, mutated paths and raw request bytes. Every answer is a
// well-formed HTTP answer below 500 (a refusal is the client's fault, never a crash or a server
// error), an /api refusal is JSON naming the problem, and the service keeps answering.
TEST_F(ApiTest, FuzzedRequestsAreAnsweredAndNeverBreakTheService) {
  const auto seeds = api_seeds();
  ASSERT_GE(seeds.size(), 3u);
  std::mt19937_64 rng(1214);
  auto c = client();
  const char* posts[] = {"/api/missions", "/api/pause", "/api/resume", "/api/cancel",
                         "/api/estop",    "/api/unlock"};  // not /api/scene/save: it writes files
  const char* gets[] = {"/api/state", "/api/missions", "/api/scene", "/api/obstacles", "/api/x"};
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(4);
  const int rounds = sweep(2000);
  int answered = 0;
  for (int n = 0; n < rounds && std::chrono::steady_clock::now() < deadline; ++n) {
    const std::string body = mutate(seeds[static_cast<std::size_t>(n) % seeds.size()], rng, seeds);
    std::string what;
    auto send = [&]() -> httplib::Result {
      switch (n % 4) {
        case 0:
        case 1: {
          const char* path = posts[static_cast<std::size_t>(n / 4) % std::size(posts)];
          what = std::string("POST ") + path + " " + body;
          return c.Post(path, body, "application/json");
        }
        case 2:
          what = "PUT /api/obstacles " + body;
          return c.Put("/api/obstacles", body, "application/json");
        default: {
          std::string path =
              mutate(gets[static_cast<std::size_t>(n / 4) % std::size(gets)], rng, seeds);
          for (char& ch : path)  // a request target has no blanks or control bytes (raw: below)
            if (static_cast<unsigned char>(ch) <= ' ' || static_cast<unsigned char>(ch) >= 0x7f)
              ch = '%';
          if (path.empty() || path[0] != '/') path.insert(path.begin(), '/');
          what = "GET " + path;
          return c.Get(path);
        }
      }
    };
    const httplib::Result r = send();
    ASSERT_TRUE(r) << what << ": no answer (" << httplib::to_string(r.error()) << ")";
    ASSERT_LT(r->status, 500) << what << " -> " << r->body;
    if (r->status >= 400 && what.find(" /api/") != std::string::npos) {
      const json j = json::parse(r->body, nullptr, false);
      ASSERT_TRUE(j.is_object() && j.contains("error")) << what << " -> " << r->body;
    }
    ++answered;
    // Raw bytes: a mutated request line and headers straight onto the socket.
    if (n % 10 == 0) {
      const std::string raw = mutate("POST /api/missions HTTP/1.1\r\nHost: x\r\nContent-Length: " +
                                         std::to_string(body.size()) + "\r\n\r\n" + body,
                                     rng, seeds);
      const std::string line = raw_exchange(port_, raw);
      if (!line.empty()) {
        ASSERT_EQ(line.rfind("HTTP/1.1 ", 0), 0u) << "'" << line << "' for " << raw;
        ASSERT_LT(std::atoi(line.c_str() + 9), 500) << "'" << line << "' for " << raw;
      }
    }
  }
  EXPECT_GE(answered, std::min(rounds, 100));
  // Still serving, in a consistent state.
  const json s = get_state();
  EXPECT_TRUE(s.contains("mode")) << s.dump();
}
