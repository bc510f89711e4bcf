#include <gtest/gtest.h>

#include "vehicle_core.h"

#include <chrono>
#include <fstream>
#include <thread>

#include <fmt/format.h>
#include "io/pty.hpp"
#include "io/serial_port.hpp"

#include "sim/sim_world_server.hpp"

using namespace mecanum;
using namespace std::chrono_literals;

namespace {
/// Polls `f` every 10 ms until it returns true, at most `limit`.
template <typename F>
bool eventually(F f, std::chrono::milliseconds limit = 2000ms) {
  for (auto end = std::chrono::steady_clock::now() + limit;
       std::chrono::steady_clock::now() < end;) {
    if (f()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return f();
}
}  // namespace

TEST(SerialPort, RawBytesBothWaysOverARealPty) {
  auto pty = io::Pty::open();
  ASSERT_TRUE(pty) << pty.error();
  io::Pty p = std::move(pty).take();
  auto port = io::SerialPort::open(p.path(), 57600);
  ASSERT_TRUE(port) << port.error();
  io::SerialPort s = std::move(port).take();
  p.write("200:1.5708:0.0000\n\x01\xff");
  std::string got;
  ASSERT_TRUE(eventually([&] {
    auto r = s.read_available();
    if (r) got += *r;
    return got.size() >= 20;
  }));
  EXPECT_EQ(got, std::string("200:1.5708:0.0000\n\x01\xff"));  // raw: no translation, no echo
  ASSERT_TRUE(s.write("V 1 2 3\r\n"));
  std::string back;
  ASSERT_TRUE(eventually([&] { return (back += p.read()).size() >= 9; }));
  EXPECT_EQ(back, "V 1 2 3\r\n");
}

TEST(SerialPort, ClearErrors) {
  EXPECT_NE(io::SerialPort::open("/dev/nonexistent-port", 57600)
                .error()
                .find("cannot open /dev/nonexistent-port"),
            std::string::npos);
  auto pty = io::Pty::open();
  ASSERT_TRUE(pty);
  EXPECT_NE(io::SerialPort::open(pty->path(), 12345).error().find("unsupported baud rate 12345"),
            std::string::npos);
  const std::string file = ::testing::TempDir() + "/not-a-tty";
  std::ofstream(file) << "x";
  EXPECT_NE(io::SerialPort::open(file, 57600).error().find("is not a serial port"),
            std::string::npos);
}

TEST(SerialLink, TalksToTheSimulatedFirmware) {
  Scene s;
  s.workspace = {-1000, 1000, -1000, 1000};
  s.vehicle_radius = 275;
  sim::SimWorldOptions o;
  o.port = 0;
  o.world = sim::WorldConfig::ideal_world();
  auto server = sim::SimWorldServer::start(s, o);
  ASSERT_TRUE(server) << server.error();
  io::SerialLink link((*server)->serial_path(), 57600);
  ASSERT_TRUE(link.send_line("$I"));
  std::vector<std::string> lines;
  ASSERT_TRUE(eventually([&] {
    for (auto& l : link.poll_lines()) lines.push_back(l);
    return lines.size() >= 2;
  }));
  EXPECT_EQ(lines[0], std::string("[VER:") + mecanum_fw::kVersion + "]");
  EXPECT_EQ(lines[1], "ok");
}

TEST(SerialLink, ReconnectsWhenThePortComesBack) {
  const std::string path = ::testing::TempDir() + "/mecanum-test-vehicle";
  io::SerialLink link(path, 57600);
  EXPECT_FALSE(link.ensure_open());  // nothing there yet
  EXPECT_NE(link.last_error().find("cannot open"), std::string::npos);
  {
    auto pty = io::Pty::open();
    ASSERT_TRUE(pty);
    io::Pty p = std::move(pty).take();
    ASSERT_TRUE(p.link(path));
    ASSERT_TRUE(eventually([&] { return link.ensure_open(); }));
    EXPECT_EQ(link.reconnects(), 0);
    p.write("ok\r\n");
    std::vector<std::string> lines;
    ASSERT_TRUE(eventually([&] {
      for (auto& l : link.poll_lines()) lines.push_back(l);
      return !lines.empty();
    }));
    EXPECT_EQ(lines[0], "ok");
  }  // the device goes away (Bluetooth dropped)
  EXPECT_TRUE(eventually([&] {
    link.poll_lines();
    return !link.connected();
  }));
  auto again = io::Pty::open();
  ASSERT_TRUE(again);
  io::Pty second = std::move(again).take();
  ASSERT_TRUE(second.link(path));
  EXPECT_TRUE(eventually([&] { return link.ensure_open(); }));
  EXPECT_EQ(link.reconnects(), 1);
}

#include "io/http_server.hpp"
#include "io/tracker_client.hpp"

namespace {
std::unique_ptr<sim::SimWorldServer> sim_world() {
  Scene s;
  s.workspace = {-1000, 1000, -1000, 1000};
  s.vehicle_radius = 275;
  s.start = {100, -200, 0.5};
  sim::SimWorldOptions o;
  o.port = 0;
  o.world = sim::WorldConfig::ideal_world();
  auto server = sim::SimWorldServer::start(s, o);
  EXPECT_TRUE(server) << server.error();
  return std::move(server).take();
}
}  // namespace

TEST(TrackerClient, ReadsBodiesAndReportsErrorsClearly) {
  auto world = sim_world();
  auto c = io::TrackerClient::connect(fmt::format("http://127.0.0.1:{}", world->port()));
  ASSERT_TRUE(c) << c.error();
  auto client = std::move(c).take();
  // Ready once the first camera frame is served (readiness, not a guessed delay).
  ASSERT_TRUE(eventually([&] { return client->body(53, 5).has_value(); }));
  const auto b = client->body(53, 5);
  ASSERT_TRUE(b) << b.error();
  EXPECT_NEAR(b->pose.x, 100, 1e-6);
  EXPECT_NEAR(b->pose.y, -200, 1e-6);
  EXPECT_NEAR(b->pose.phi, 0.5, 1e-9);
  EXPECT_GT(b->round_trip_ms, 0.0);
  EXPECT_NE(client->body(80, 5).error().find("no body with marker distance 80"), std::string::npos);
  EXPECT_EQ(client->body(80, 5).kind(), io::TrackerError::kNotFound);
  const auto markers = client->get_json("/data?markers");
  ASSERT_TRUE(markers);
  EXPECT_EQ((*markers)["markers"].size(), 6u);

  EXPECT_NE(io::TrackerClient::connect("ftp://x").error().find("must start with http://"),
            std::string::npos);
  EXPECT_NE(io::TrackerClient::connect("http://127.0.0.1:99999").error().find("bad port"),
            std::string::npos);
  // Nobody listening: a clear error within the timeout, not a hang.
  auto dead = std::move(io::TrackerClient::connect("http://127.0.0.1:1", 100ms)).take();
  EXPECT_NE(dead->body(53).error().find("does not answer"), std::string::npos);
  EXPECT_EQ(dead->body(53).kind(), io::TrackerError::kUnreachable);
}

TEST(TrackerClient, GarbageAnswersAreRejected) {
  io::HttpServer bad([](const std::string&, const std::string& q) -> io::HttpResponse {
    if (q.find("body=1") == 0)
      return {200, "application/json", "{\"x\": 1, \"y\": \"two\", \"phi\": 0}"};
    return {200, "text/html", "<html>not json</html>"};
  });
  auto port = bad.start("127.0.0.1", 0);
  ASSERT_TRUE(port) << port.error();
  auto client =
      std::move(io::TrackerClient::connect(fmt::format("http://127.0.0.1:{}", *port))).take();
  EXPECT_NE(client->body(1).error().find("garbage"), std::string::npos);
  EXPECT_EQ(client->body(1).kind(), io::TrackerError::kGarbage);
  EXPECT_NE(client->body(2).error().find("not JSON"), std::string::npos);
  EXPECT_EQ(client->body(2).kind(), io::TrackerError::kGarbage);
}

TEST(TrackerPoller, PollsInItsOwnThread) {
  auto world = sim_world();
  auto client =
      std::move(io::TrackerClient::connect(fmt::format("http://127.0.0.1:{}", world->port())))
          .take();
  const auto t0 = std::chrono::steady_clock::now();
  io::TrackerPoller poller(std::move(client), 53, 5, 100.0, [t0] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  ASSERT_TRUE(eventually([&] { return poller.requests() >= 10; }));
  const auto s = poller.latest();
  ASSERT_TRUE(s && s->body) << (s ? s->error : "no sample");
  EXPECT_NEAR(s->body->pose.x, 100, 1e-6);
  EXPECT_EQ(poller.failures(), 0);
}
