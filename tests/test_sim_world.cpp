// The simulated lab through its real interfaces: HTTP on 127.0.0.1 (an
// ephemeral port) and a real pty, with the server running in real time.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <cairo.h>
#include <fcntl.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <memory>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/sim_world_server.hpp"

using namespace mecanum;
using nlohmann::json;

namespace {

Scene hall() {
  Scene s;
  s.name = "test-hall";
  s.workspace = {-2000, 2000, -1500, 1500};
  s.vehicle_radius = 275;
  s.obstacles = {CircleObstacle{{1200, 800}, 200}};
  s.start = {-1000, -500, 0.0};
  s.goal = {1000, 0, 0};
  return s;
}

struct Serial {
  int fd;
  explicit Serial(const std::string& path)
      : fd(::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK)) {
    termios t{};
    tcgetattr(fd, &t);
    cfmakeraw(&t);
    tcsetattr(fd, TCSANOW, &t);
  }
  ~Serial() { ::close(fd); }
  void write(const std::string& s) const {
    ASSERT_EQ(::write(fd, s.data(), s.size()), static_cast<ssize_t>(s.size()));
  }
  std::string read() const {
    std::string out;
    char buf[512];
    for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;)
      out.append(buf, static_cast<std::size_t>(n));
    return out;
  }
};

void sleep_ms(int ms) {
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
}

using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;

/// The image in a PNG (cairo ARGB32); null when the bytes are no PNG.
Surface decode_png(const std::string& png) {
  struct Reader {
    const std::string* data;
    std::size_t pos = 0;
  } reader{&png};
  Surface img(cairo_image_surface_create_from_png_stream(
                  [](void* c, unsigned char* out, unsigned int len) {
                    auto* rd = static_cast<Reader*>(c);
                    if (rd->pos + len > rd->data->size()) return CAIRO_STATUS_READ_ERROR;
                    std::memcpy(out, rd->data->data() + rd->pos, len);
                    rd->pos += len;
                    return CAIRO_STATUS_SUCCESS;
                  },
                  &reader),
              &cairo_surface_destroy);
  if (cairo_surface_status(img.get()) != CAIRO_STATUS_SUCCESS)
    return {nullptr, &cairo_surface_destroy};
  cairo_surface_flush(img.get());
  return img;
}

/// Colour (r, g, b) of pixel (x, y).
std::array<int, 3> pixel(cairo_surface_t* img, int x, int y) {
  const unsigned char* px = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  const uint32_t v = *reinterpret_cast<const uint32_t*>(px + y * stride + 4 * x);
  return {static_cast<int>((v >> 16) & 255), static_cast<int>((v >> 8) & 255),
          static_cast<int>(v & 255)};
}

/// Pixels of a PNG whose colour is within 3 of `rgb` in every channel (-1: no PNG).
int count_pixels(const std::string& png, std::array<int, 3> rgb) {
  const Surface img = decode_png(png);
  if (!img) return -1;
  int n = 0;
  for (int y = 0; y < cairo_image_surface_get_height(img.get()); ++y)
    for (int x = 0; x < cairo_image_surface_get_width(img.get()); ++x) {
      const auto c = pixel(img.get(), x, y);
      n += std::abs(c[0] - rgb[0]) <= 3 && std::abs(c[1] - rgb[1]) <= 3 &&
           std::abs(c[2] - rgb[2]) <= 3;
    }
  return n;
}

class SimWorldTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sim::SimWorldOptions o;
    o.port = 0;
    o.world = sim::WorldConfig::ideal_world(5);
    auto s = sim::SimWorldServer::start(hall(), o);
    ASSERT_TRUE(s) << s.error();
    server = std::move(s).take();
    client = std::make_unique<httplib::Client>("127.0.0.1", server->port());
    client->set_connection_timeout(2, 0);
    client->set_read_timeout(2, 0);
    // Ready once the tracker serves its first frame (a readiness signal, not a guessed delay).
    for (int k = 0; k < 200; ++k) {
      auto r = client->Get("/data?body=53$5");
      if (r && r->status == 200) return;
      sleep_ms(5);
    }
    FAIL() << "the simulated tracker served no frame within 1 s";
  }
  json get_json(const std::string& target, int want_status = 200) {
    auto r = client->Get(target.c_str());
    EXPECT_TRUE(r) << target;
    if (!r) return {};
    EXPECT_EQ(r->status, want_status) << target << ": " << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/json") << target;
    return json::parse(r->body);
  }
  std::unique_ptr<sim::SimWorldServer> server;
  std::unique_ptr<httplib::Client> client;
};

}  // namespace

TEST_F(SimWorldTest, EveryTrackerEndpointHasTheDocumentedShape) {
  auto index = client->Get("/index.html");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->status, 200);
  EXPECT_NE(index->body.find("/data?markers"), std::string::npos);

  const json cams = get_json("/cameras");
  ASSERT_TRUE(cams["cameras"].is_array());
  EXPECT_EQ(cams["cameras"][0]["fps"], 100);

  for (const char* h : {"/data?homography=-2", "/data?homography=-1"}) {
    const json j = get_json(h);
    ASSERT_EQ(j["homography"].size(), 3u);
    EXPECT_TRUE(j["calibrated"].get<bool>());
  }
  get_json("/data?homography=5", 400);

  const json markers = get_json("/data?markers");
  ASSERT_EQ(markers["markers"].size(), 6u);  // 4 calibration markers + the vehicle's pair
  for (const auto& m : markers["markers"]) {
    EXPECT_TRUE(m["nr"].is_number_integer());
    EXPECT_TRUE(m["x"].is_number() && m["y"].is_number() && m["r"].is_number());
  }
  EXPECT_DOUBLE_EQ(markers["markers"][0]["x"].get<double>(), -525.0);

  const json bodies = get_json("/data?bodies");
  ASSERT_EQ(bodies["bodies"].size(), 1u);
  EXPECT_NEAR(bodies["bodies"][0]["dist"].get<double>(), 53.0, 1e-9);
  EXPECT_TRUE(bodies["bodies"][0]["marker1"].contains("nr"));

  for (const char* q : {"/data?body=53", "/data?body=53$5", "/data?body=50$4"}) {
    const json b = get_json(q);
    EXPECT_NEAR(b["x"].get<double>(), -1000.0, 1e-6)
        << q;  // ideal tracker, vehicle at rest at the start
    EXPECT_NEAR(b["y"].get<double>(), -500.0, 1e-6);
    EXPECT_NEAR(b["phi"].get<double>(), 0.0, 1e-9);
  }
  EXPECT_TRUE(get_json("/data?body=80$5", 404).contains("error"));
  EXPECT_TRUE(get_json("/data?body=abc", 400).contains("error"));
  EXPECT_TRUE(get_json("/data?nonsense", 400).contains("error"));
  EXPECT_TRUE(get_json("/nope", 404).contains("error"));
}

TEST_F(SimWorldTest, ImagePngDecodesWithTheSceneInIt) {
  auto r = client->Get("/image.png");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "image/png");
  const Surface img = decode_png(r->body);
  ASSERT_TRUE(img);
  EXPECT_EQ(cairo_image_surface_get_width(img.get()), 832);
  EXPECT_EQ(cairo_image_surface_get_height(img.get()), 640);
  auto rgb = [&](int x, int y) { return pixel(img.get(), x, y); };
  EXPECT_EQ(rgb(2, 2), (std::array<int, 3>{248, 248, 248}));  // page background (0.97 grey)
  int obstacle = 0, vehicle = 0;
  for (int y = 0; y < 640; y += 2)
    for (int x = 0; x < 832; x += 2) {
      const auto c = rgb(x, y);
      obstacle += c[0] == 115 && c[1] == 51 && c[2] == 51;  // the physical obstacle's fill
      vehicle +=
          c[2] > 200 && c[0] < 220 && c[0] > 150 && c[1] > 180;  // the vehicle's light blue disc
    }
  EXPECT_GT(obstacle, 50);
  EXPECT_GT(vehicle, 50);
}

TEST_F(SimWorldTest, SerialClientDrivesTheVehicleAndTheWatchdogStopsIt) {
  Serial port(server->serial_path());
  ASSERT_GE(port.fd, 0);
  std::string replies;
  for (int k = 0; k < 10; ++k) {  // 1 s forward at 200 mm/s, extended command
    port.write("V 200 0 0\n");
    sleep_ms(100);
    replies += port.read();
  }
  // Each line answered with a whole "ok" line (the last may still be on its way).
  std::size_t oks = 0;
  for (std::size_t at = 0; (at = replies.find("ok\r\n", at)) != std::string::npos; at += 4) ++oks;
  EXPECT_GE(oks, 9u) << replies;
  EXPECT_EQ(replies.find("error"), std::string::npos) << replies;
  const json moved = get_json("/data?body=53");
  EXPECT_GT(moved["x"].get<double>(), -1000.0 + 80.0);  // real time: generous bound
  EXPECT_NEAR(moved["y"].get<double>(), -500.0, 2.0);
  for (int k = 0; k < 10; ++k) {  // then to the left with the thesis' legacy line
    port.write("200:3.1416:0.0000\n");
    sleep_ms(100);
  }
  const json left = get_json("/data?body=53");
  EXPECT_GT(left["y"].get<double>(), -500.0 + 80.0);
  // Silence: wait for the firmware's own word that its watchdog stops the vehicle (bounded),
  // then the physical outcome: the vehicle at rest within the promised 300 ms of braking.
  const auto silent_since = std::chrono::steady_clock::now();
  std::string heard;
  while (heard.find("[MSG:link timeout, stopping]") == std::string::npos &&
         std::chrono::steady_clock::now() - silent_since < std::chrono::seconds(3)) {
    heard += port.read();
    sleep_ms(5);
  }
  ASSERT_NE(heard.find("[MSG:link timeout, stopping]"), std::string::npos) << heard;
  const double waited_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - silent_since)
          .count();
  EXPECT_LT(waited_ms, 500 + 200) << "watchdog timeout is 500 ms";
  sleep_ms(300);  // the braking the watchdog promises
  const double x1 = get_json("/data?body=53")["x"].get<double>();
  sleep_ms(100);  // an interval to measure a speed over
  EXPECT_NEAR(get_json("/data?body=53")["x"].get<double>(), x1, 0.5);
}

TEST_F(SimWorldTest, KeepAliveTrackerRequestsTakeMillisecondsNotDelayedAcks) {
  // The runtime polls the body at 100 Hz on one keep-alive connection: each
  // answer must not wait for the client's delayed ACK (~40 ms without TCP_NODELAY).
  httplib::Client keep("127.0.0.1", server->port());
  keep.set_keep_alive(true);
  keep.set_read_timeout(2, 0);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 200; ++k) {
    auto r = keep.Get("/data?body=53$5");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200);
  }
  const double mean_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
      200;
  RecordProperty("mean_us", static_cast<int>(mean_ms * 1000));
  EXPECT_LT(mean_ms, 5.0);
}

TEST_F(SimWorldTest, IdleConnectionsDoNotStarveTheTrackerApi) {
  std::vector<int> idle;  // connected, never sending: each holds a server worker
  for (int k = 0; k < 12; ++k) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(server->port()));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    idle.push_back(fd);
  }
  double worst_ms = 0;
  for (int k = 0; k < 10; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const json b = get_json("/data?body=53");
    worst_ms = std::max(
        worst_ms,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    EXPECT_NEAR(b["x"].get<double>(), -1000.0, 1e-6);
  }
  for (int fd : idle) ::close(fd);
  RecordProperty("worst_us", static_cast<int>(worst_ms * 1000));
  EXPECT_LT(worst_ms, 50.0);
}

TEST(SimWorldImage, CameraImageShowsTheDynamicObstaclesPresentNow) {
  Scene s = hall();
  DynamicObstacle here, later;  // a standing circle, and a box that appears only much later
  here.shape = CircleObstacle{{0, 0}, 250};
  later.shape = PolygonObstacle{{{-1500, 800}, {-1000, 800}, {-1000, 1200}, {-1500, 1200}}};
  later.appear = 1e6;
  s.dynamic_obstacles = {here, later};
  sim::SimWorldOptions o;
  o.port = 0;
  o.world = sim::WorldConfig::ideal_world(5);
  auto server = sim::SimWorldServer::start(s, o);
  ASSERT_TRUE(server) << server.error();
  httplib::Client client("127.0.0.1", (*server)->port());
  client.set_read_timeout(5, 0);
  auto r = client.Get("/image.png");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  // The dynamic obstacles' orange (0.85, 0.45, 0.1): the circle of r 250 covers about
  // pi * 250^2 mm^2; at ~0.17 px/mm (4.4 m of workspace over ~760 px) that is ~5500 px. The
  // absent box would add ~5900 more.
  const int orange = count_pixels(r->body, {217, 115, 26});
  EXPECT_GT(orange, 3000);
  EXPECT_LT(orange, 8000);
  (*server)->stop();
  // Without dynamic obstacles the image has none of that colour.
  auto plain = sim::SimWorldServer::start(hall(), o);
  ASSERT_TRUE(plain) << plain.error();
  httplib::Client c2("127.0.0.1", (*plain)->port());
  c2.set_read_timeout(5, 0);
  auto r2 = c2.Get("/image.png");
  ASSERT_TRUE(r2);
  EXPECT_EQ(count_pixels(r2->body, {217, 115, 26}), 0);
}
