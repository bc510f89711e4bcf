// VDA 5050 (2.1 and 3.0) against a real mosquitto on a free loopback port:
// the vehicle service on the simulated lab with the VDA 5050 adapter, a
// fleet-controller client in the test. Every message the vehicle publishes is
// checked against the schema checks derived from the specification
// (vda5050_schema.hpp); outcomes are judged on the simulated vehicle's true
// pose. Waits are bounded in wall time and end on the awaited message.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/angle.hpp"
#include "io/mqtt_client.hpp"
#include "mosquitto_broker.hpp"
#include "service_rig.hpp"
#include "vda5050/adapter.hpp"
#include "vda5050_schema.hpp"

using namespace mecanum;
using namespace mecanum::testing;
using nlohmann::json;
using vda5050::Version;

namespace {

// ------------------------------------------------------------ units and parsing (no broker)

TEST(Vda5050Units, MetresAndTheVehicleFrameInOnePlace) {
  EXPECT_DOUBLE_EQ(vda5050::mm_from_m(1.25), 1250.0);
  EXPECT_DOUBLE_EQ(vda5050::m_from_mm(-340.0), -0.34);
  const Pose2 p = vda5050::world_from_map(-1.6, 0.5, 1.0);
  EXPECT_DOUBLE_EQ(p.x, -1600.0);
  EXPECT_DOUBLE_EQ(p.y, 500.0);
  EXPECT_DOUBLE_EQ(p.phi, 1.0);
  // Heading +90 deg, moving +y in the world at 200 mm/s: forward (vx) 0.2 m/s in the vehicle frame.
  const Twist2 v = vda5050::vehicle_velocity_m({0, 0, M_PI / 2}, {0, 200, 0.5});
  EXPECT_NEAR(v.vx, 0.2, 1e-12);
  EXPECT_NEAR(v.vy, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(v.omega, 0.5);
}

TEST(Vda5050Url, ParsesAndRefuses) {
  auto ok = vda5050::parse_mqtt_url("mqtt://127.0.0.1:1884");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->first, "127.0.0.1");
  EXPECT_EQ(ok->second, 1884);
  EXPECT_FALSE(vda5050::parse_mqtt_url("http://x:1"));
  EXPECT_FALSE(vda5050::parse_mqtt_url("mqtt://x:99999"));
  EXPECT_FALSE(vda5050::parse_mqtt_url("mqtt://:1883"));
}

json node(const std::string& id, int seq, double x, double y, bool released = true,
          std::optional<double> theta = std::nullopt, Version v = Version::k2_1) {
  json p{{"x", x}, {"y", y}, {"mapId", "hall"}};
  if (theta) p["theta"] = *theta;
  if (v == Version::k2_1) {
    p["allowedDeviationXY"] = 0.01;
  } else {
    p["allowedDeviationXY"] = {{"a", 0.01}, {"b", 0.01}, {"theta", 0.0}};
  }
  p["allowedDeviationTheta"] = 0.02;
  return {{"nodeId", id},
          {"sequenceId", seq},
          {"released", released},
          {"nodePosition", p},
          {"actions", json::array()}};
}
json edge(const std::string& id, int seq, const std::string& a, const std::string& b,
          bool released = true) {
  return {{"edgeId", id},     {"sequenceId", seq}, {"released", released},
          {"startNodeId", a}, {"endNodeId", b},    {"actions", json::array()}};
}
json order_msg(Version v, const std::string& id, int update, json nodes, json edges) {
  return {{"headerId", 1},
          {"timestamp", "2026-12-14T12:00:00.000Z"},
          {"version", v == Version::k2_1 ? "2.1.0" : "3.0.0"},
          {"manufacturer", "acme"},
          {"serialNumber", "v1"},
          {"orderId", id},
          {"orderUpdateId", update},
          {"nodes", std::move(nodes)},
          {"edges", std::move(edges)}};
}

TEST(Vda5050Order, ParsesAGraphAndItsBase) {
  const json m = order_msg(Version::k2_1, "o1", 0,
                           {node("a", 0, 0, 0), node("b", 2, 1, 0), node("c", 4, 1, 1, false)},
                           {edge("ab", 1, "a", "b"), edge("bc", 3, "b", "c", false)});
  auto o = vda5050::parse_order(m.dump(), Version::k2_1, "acme", "v1", "hall");
  ASSERT_TRUE(o) << o.error().description;
  EXPECT_EQ(o->base_nodes, 2u);
  EXPECT_EQ(o->base_edges, 1u);
  EXPECT_DOUBLE_EQ(o->nodes[1].x, 1.0);  // still metres here: the adapter converts
  EXPECT_DOUBLE_EQ(*o->nodes[1].deviation_xy, 0.01);
}

TEST(Vda5050Order, RejectsBrokenGraphsWithTheVersionsErrorType) {
  struct Case {
    const char* what;
    json msg;
    const char* type2;
    const char* type3;
  };
  auto mk = [](json nodes, json edges) { return order_msg(Version::k2_1, "o", 0, nodes, edges); };
  std::vector<Case> cases{
      {"sequence gap", mk({node("a", 0, 0, 0), node("b", 4, 1, 0)}, {edge("ab", 1, "a", "b")}),
       "orderError", "INVALID_ORDER"},
      {"edge not connecting",
       mk({node("a", 0, 0, 0), node("b", 2, 1, 0)}, {edge("ab", 1, "a", "x")}), "orderError",
       "INVALID_ORDER"},
      {"edges missing", mk({node("a", 0, 0, 0), node("b", 2, 1, 0)}, json::array()), "orderError",
       "INVALID_ORDER"},
      {"released after horizon",
       mk({node("a", 0, 0, 0), node("b", 2, 1, 0, false), node("c", 4, 2, 0)},
          {edge("ab", 1, "a", "b", false), edge("bc", 3, "b", "c")}),
       "orderError", "INVALID_ORDER"},
      {"not json", "{", "validationError", "VALIDATION_FAILURE"},
      {"missing field",
       [] {
         json j = order_msg(Version::k2_1, "o", 0, json::array(), json::array());
         j.erase("nodes");
         return j;
       }(),
       "validationError", "VALIDATION_FAILURE"},
      {"wrong type",
       [] {
         json j = order_msg(Version::k2_1, "o", 0, json::array(), json::array());
         j["orderUpdateId"] = "1";
         return j;
       }(),
       "validationError", "VALIDATION_FAILURE"},
      {"node action",
       [] {
         json n = node("a", 0, 0, 0);
         n["actions"] =
             json::array({{{"actionId", "x"}, {"actionType", "pick"}, {"blockingType", "HARD"}}});
         return order_msg(Version::k2_1, "o", 0, {n}, json::array());
       }(),
       "unsupportedActionError", "UNSUPPORTED_PARAMETER"},
      {"other map",
       [] {
         json n = node("a", 0, 0, 0);
         n["nodePosition"]["mapId"] = "elsewhere";
         return order_msg(Version::k2_1, "o", 0, {n}, json::array());
       }(),
       "orderError", "UNKNOWN_MAP_ID"},
      // The heading turns along the whole way between nodes: a fixed heading or rotation
      // rate on an edge cannot be honoured, so it is rejected (not ignored).
      {"edge orientation",
       [] {
         json e = edge("ab", 1, "a", "b");
         e["orientation"] = 0.5;
         return order_msg(Version::k2_1, "o", 0, {node("a", 0, 0, 0), node("b", 2, 1, 0)}, {e});
       }(),
       "orderError", "UNSUPPORTED_PARAMETER"},
      {"edge maxRotationSpeed",
       [] {
         json e = edge("ab", 1, "a", "b");
         e["maxRotationSpeed"] = 0.5;
         return order_msg(Version::k2_1, "o", 0, {node("a", 0, 0, 0), node("b", 2, 1, 0)}, {e});
       }(),
       "orderError", "UNSUPPORTED_PARAMETER"},
  };
  for (const auto& c : cases)
    for (Version v : {Version::k2_1, Version::k3_0}) {
      json m = c.msg;
      std::string payload = m.is_string() ? m.get<std::string>() : "";
      if (!m.is_string()) {
        m["version"] = v == Version::k2_1 ? "2.1.0" : "3.0.0";
        if (v == Version::k3_0)
          for (auto& n : m["nodes"])
            if (n.contains("nodePosition"))
              n["nodePosition"]["allowedDeviationXY"] = {{"a", 0.01}, {"b", 0.01}, {"theta", 0.0}};
        payload = m.dump();
      }
      auto o = vda5050::parse_order(payload, v, "acme", "v1", "hall");
      ASSERT_FALSE(o) << c.what;
      EXPECT_EQ(o.error().type, v == Version::k2_1 ? c.type2 : c.type3)
          << c.what << ": " << o.error().description;
    }
  // Bounded cost: an oversized message is refused before it is parsed.
  auto big = vda5050::parse_order(std::string(70000, ' '), Version::k2_1, "acme", "v1", "hall");
  ASSERT_FALSE(big);
  EXPECT_EQ(big.error().type, "validationError");
}

TEST(Vda5050Order, EdgeSpeedIsKeptPerVersionAndRotationForbiddenIsRejected) {
  for (Version v : {Version::k2_1, Version::k3_0}) {
    json e = edge("ab", 1, "a", "b");
    e[v == Version::k2_1 ? "maxSpeed" : "maximumSpeed"] = 0.08;
    json m = order_msg(v, "o", 0,
                       {node("a", 0, 0, 0, true, {}, v), node("b", 2, 1, 0, true, {}, v)}, {e});
    auto o = vda5050::parse_order(m.dump(), v, "acme", "v1", "hall");
    ASSERT_TRUE(o) << o.error().description;
    ASSERT_TRUE(o->edges[0].max_speed);
    EXPECT_DOUBLE_EQ(*o->edges[0].max_speed, 0.08);  // m/s: the adapter converts
    m["edges"][0][v == Version::k2_1 ? "maxSpeed" : "maximumSpeed"] = 0.0;
    auto zero = vda5050::parse_order(m.dump(), v, "acme", "v1", "hall");
    ASSERT_FALSE(zero);
    EXPECT_EQ(zero.error().type, v == Version::k2_1 ? "validationError" : "VALIDATION_FAILURE");
  }
  // 2.1: rotationAllowed = false cannot be honoured (true is what the vehicle does anyway).
  json e = edge("ab", 1, "a", "b");
  e["rotationAllowed"] = true;
  json m = order_msg(Version::k2_1, "o", 0, {node("a", 0, 0, 0), node("b", 2, 1, 0)}, {e});
  EXPECT_TRUE(vda5050::parse_order(m.dump(), Version::k2_1, "acme", "v1", "hall"));
  m["edges"][0]["rotationAllowed"] = false;
  auto o = vda5050::parse_order(m.dump(), Version::k2_1, "acme", "v1", "hall");
  ASSERT_FALSE(o);
  EXPECT_EQ(o.error().type, "orderError");
  EXPECT_NE(o.error().description.find("rotationAllowed"), std::string::npos);
}

// ------------------------------------------------------------ against the broker

/// The fleet controller's side: one client subscribed to the vehicle's topics.
class Fleet {
 public:
  Fleet(int port, std::string prefix, bool v3) : prefix_(std::move(prefix)), v3_(v3) {
    io::MqttOptions o;
    o.port = port;
    o.client_id = "fleet-" + std::to_string(getpid()) + "-" + std::to_string(counter()++);
    o.subscriptions = {prefix_ + "#"};
    auto c = io::MqttClient::connect(o);
    EXPECT_TRUE(c) << c.error();
    if (c) client_ = std::move(c).take();
  }
  static int& counter() {
    static int n = 0;
    return n;
  }
  void send(const std::string& leaf, const json& j) {
    ASSERT_TRUE(client_->publish({prefix_ + leaf, j.dump(), 0, false}));
  }
  /// Receives until pred(leaf, message) holds (true) or `seconds` of wall time pass.
  bool wait(const std::function<bool(const std::string&, const json&)>& pred, double seconds = 20) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      auto m = client_->next(std::chrono::milliseconds(20));
      if (!m) continue;
      const std::string leaf = m->topic.substr(m->topic.rfind('/') + 1);
      if (leaf == "order" || leaf == "instantActions") continue;  // our own
      json j = json::parse(m->payload, nullptr, false);
      EXPECT_FALSE(j.is_discarded()) << leaf << ": not JSON";
      if (j.is_discarded()) continue;
      ++received_;
      for (const auto& problem : vda_schema::validate(leaf, j, v3_))
        ADD_FAILURE() << leaf << " does not follow the schema: " << problem << "\n" << j.dump();
      // A vehicle that (re)connects starts a new session: its headerIds start again.
      if (leaf == "connection" && j["connectionState"] == "ONLINE") header_.clear();
      if (leaf == "state" || leaf == "visualization" || leaf == "connection") {
        auto& last = header_[leaf];
        if (!(leaf == "connection" && j["headerId"] == 0)) {  // the will carries a fixed id
          EXPECT_GT(j["headerId"].get<long>(), last) << leaf << " headerId must increase";
          last = j["headerId"].get<long>();
        }
      }
      if (leaf == "state") state_ = j;
      if (pred(leaf, m->retained ? json{{"retained", true}, {"msg", j}} : j)) return true;
    }
    return false;
  }
  bool wait_state(const std::function<bool(const json&)>& pred, double seconds = 20) {
    if (!state_.is_null() && pred(state_)) return true;
    return wait([&](const std::string& leaf, const json& j) { return leaf == "state" && pred(j); },
                seconds);
  }
  const json& state() const { return state_; }
  long received() const { return received_; }

 private:
  std::string prefix_;
  bool v3_;
  std::unique_ptr<io::MqttClient> client_;
  json state_;
  std::map<std::string, long> header_;
  long received_ = 0;
};

bool has_error(const json& state, const std::string& type) {
  for (const auto& e : state["errors"])
    if (e["errorType"] == type) return true;
  return false;
}
std::string action_status(const json& state, bool v3, const std::string& id) {
  for (const auto& a : state[v3 ? "instantActionStates" : "actionStates"])
    if (a["actionId"] == id) return a["actionStatus"];
  return "";
}

// Whether the state carries an error that names the order (how a rejection is answered).
bool references_order(const json& state, const std::string& order_id) {
  for (const auto& e : state["errors"])
    for (const auto& r : e.value("errorReferences", json::array()))
      if (r["referenceKey"] == "orderId" && r["referenceValue"] == order_id) return true;
  return false;
}

double true_speed(const TruthSample& s) {
  return std::hypot(s.twist.vx, s.twist.vy);
}

class Vda : public ::testing::TestWithParam<Version> {
 protected:
  void SetUp() override {
    ASSERT_NE(broker_.port(), 0) << broker_.error();
    scene_ = load_test_scene(scene_name());
    // 8 simulated seconds per wall second: orders finish fast, the adapter still sees every node.
    rig_ = std::make_unique<ServiceRig>(scene_, 1, false, 8.0);
    rig_->start();
    vda5050::AdapterConfig c;
    c.version = GetParam();
    c.port = broker_.port();
    c.manufacturer = "acme";
    c.serial = "v1";
    c.map_id = "hall";
    adapter_ = std::make_unique<vda5050::VdaAdapter>(rig_->svc(), c);
    fleet_ = std::make_unique<Fleet>(broker_.port(), adapter_->topic(""), v3());
    auto r = adapter_->start();
    ASSERT_TRUE(r) << r.error();
    ASSERT_TRUE(fleet_->wait_state([](const json&) { return true; }));
  }
  void TearDown() override {
    if (adapter_) adapter_->stop();
    adapter_.reset();
    rig_.reset();
  }
  [[nodiscard]] virtual std::string scene_name() const { return "demo-hall"; }
  bool v3() const { return GetParam() == Version::k3_0; }
  const char* err(const char* t2, const char* t3) const { return v3() ? t3 : t2; }
  json node(const std::string& id, int seq, double x, double y, bool released = true,
            std::optional<double> theta = std::nullopt) const {
    return ::node(id, seq, x, y, released, theta, GetParam());
  }
  json order(const std::string& id, int update, json nodes, json edges) const {
    json o = order_msg(GetParam(), id, update, std::move(nodes), std::move(edges));
    if (v3())
      for (auto& e : o["edges"]) {  // 3.0 edges name no nodes: the sequence connects them
        e.erase("startNodeId");
        e.erase("endNodeId");
      }
    return o;
  }
  json instant(const std::string& id, const std::string& type) const {
    json j = order_msg(GetParam(), "", 0, json::array(), json::array());
    j.erase("orderId");
    j.erase("orderUpdateId");
    j.erase("nodes");
    j.erase("edges");
    j["actions"] =
        json::array({{{"actionId", id}, {"actionType", type}, {"blockingType", "NONE"}}});
    return j;
  }
  /// The true pose is within `xy` (m) and `theta` of (x, y, phi).
  void expect_at(double x, double y, double phi, double xy, double theta, const std::string& what) {
    const TruthSample t = rig_->last_truth();
    EXPECT_LE((t.pose.position() - Vec2{x * 1000, y * 1000}).norm(), xy * 1000) << what;
    EXPECT_LE(std::abs(angle_diff(t.pose.phi, phi)), theta) << what;
  }
  bool idle_at(const json& s, const std::string& node) const {
    return s["lastNodeId"] == node && s["nodeStates"].empty() && !s["driving"].get<bool>();
  }

  MosquittoBroker broker_;
  Scene scene_;
  std::unique_ptr<ServiceRig> rig_;
  std::unique_ptr<vda5050::VdaAdapter> adapter_;
  std::unique_ptr<Fleet> fleet_;
};

TEST_P(Vda, OnlineRetainedAndTheFactsheetAnswers) {
  // A client that connects later still sees ONLINE and the factsheet: both retained.
  Fleet late(broker_.port(), adapter_->topic(""), v3());
  bool online = false, factsheet = false;
  EXPECT_TRUE(late.wait(
      [&](const std::string& leaf, const json& j) {
        if (j.contains("retained")) {
          if (leaf == "connection") online = j["msg"]["connectionState"] == "ONLINE";
          if (leaf == "factsheet") {
            factsheet = true;
            const auto& t = j["msg"]["typeSpecification"];
            EXPECT_EQ(t[v3() ? "mobileRobotKinematics" : "agvKinematic"],
                      v3() ? "OMNIDIRECTIONAL" : "OMNI");
            // The scene's 200 mm/s, in metres.
            EXPECT_DOUBLE_EQ(j["msg"]["physicalParameters"][v3() ? "maximumSpeed" : "speedMax"],
                             0.2);
          }
        }
        return online && factsheet;
      },
      5));
  fleet_->send("instantActions", instant("fs1", "factsheetRequest"));
  EXPECT_TRUE(
      fleet_->wait([](const std::string& leaf, const json&) { return leaf == "factsheet"; }, 5));
  EXPECT_TRUE(fleet_->wait_state(
      [&](const json& s) { return action_status(s, v3(), "fs1") == "FINISHED"; }, 5));
  fleet_->send("instantActions", instant("sr1", "stateRequest"));
  EXPECT_TRUE(fleet_->wait_state(
      [&](const json& s) { return action_status(s, v3(), "sr1") == "FINISHED"; }, 5));
  // Not supported: FAILED with an error, never ignored.
  fleet_->send("instantActions", instant("x1", "liftFork"));
  EXPECT_TRUE(fleet_->wait_state(
      [&](const json& s) {
        return action_status(s, v3(), "x1") == "FAILED" &&
               has_error(s, err("unsupportedActionError", "UNSUPPORTED_PARAMETER"));
      },
      5));
  fleet_->send("instantActions", instant("ip1", v3() ? "initializePosition" : "initPosition"));
  EXPECT_TRUE(fleet_->wait_state(
      [&](const json& s) { return action_status(s, v3(), "ip1") == "FAILED"; }, 5));
}

TEST_P(Vda, ThreeNodeOrderIsDrivenNodeByNodeToItsLastNode) {
  fleet_->send("order", order("o1", 0,
                              {node("n0", 0, -1.6, -1.1), node("n2", 2, -0.9, -1.1),
                               node("n4", 4, -0.9, -0.5, true, 1.5708)},
                              {edge("e1", 1, "n0", "n2"), edge("e3", 3, "n2", "n4")}));
  std::vector<std::string> last_nodes;
  bool saw_driving = false;
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) {
        if (s["orderId"] != "o1") return false;  // the state from before the order
        if (last_nodes.empty() || last_nodes.back() != s["lastNodeId"])
          last_nodes.push_back(s["lastNodeId"]);
        saw_driving = saw_driving || s["driving"].get<bool>();
        return idle_at(s, "n4");
      },
      30))
      << fleet_->state().dump();
  EXPECT_TRUE(saw_driving);
  EXPECT_EQ(last_nodes, (std::vector<std::string>{"n0", "n2", "n4"}));
  EXPECT_EQ(fleet_->state()["lastNodeSequenceId"], 4);
  EXPECT_TRUE(fleet_->state()["edgeStates"].empty());
  // n2, a quarter-turn corner passed at speed, is traversed within its allowedDeviationXY
  // (0.01 m; the scene's blend tolerance alone cuts 30 mm): the true vehicle's closest approach.
  double nearest_n2 = 1e9, slowest_n2 = 1e9;
  for (const auto& t : rig_->truth()) {
    const double d = (t.pose.position() - Vec2{-900, -1100}).norm();
    nearest_n2 = std::min(nearest_n2, d);
    if (d < 50) slowest_n2 = std::min(slowest_n2, true_speed(t));
  }
  EXPECT_LE(nearest_n2, 10.0) << "mm from n2";
  EXPECT_GT(slowest_n2, 20.0) << "mm/s at n2: passed, not stopped at";
  RecordProperty("closest_to_n2_um", static_cast<int>(1000 * nearest_n2));
  // Within the order's allowedDeviationXY (0.01 m) and allowedDeviationTheta (0.02 rad): true pose.
  expect_at(-0.9, -0.5, 1.5708, 0.01, 0.02, "n4");
  const auto& pos = fleet_->state()[v3() ? "mobileRobotPosition" : "agvPosition"];
  EXPECT_NEAR(pos["x"].get<double>(), -0.9, 0.01);
  EXPECT_NEAR(pos["y"].get<double>(), -0.5, 0.01);
  // A new order is accepted once idle (here: starting where it stands; that node is traversed
  // at once, so a tolerance below the vehicle's is no reason to refuse it).
  json start = node("n4", 0, -0.9, -0.5);
  start["nodePosition"]["allowedDeviationXY"] =
      v3() ? json{{"a", 0.002}, {"b", 0.002}, {"theta", 0.0}} : json(0.002);
  fleet_->send("order",
               order("o2", 0, {start, node("n6", 2, -1.6, -0.5)}, {edge("e5", 1, "n4", "n6")}));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) { return s["orderId"] == "o2" && idle_at(s, "n6"); }, 30));
  expect_at(-1.6, -0.5, 1.5708, 0.01, 0.02, "n6");
}

TEST_P(Vda, NodeThetaAndEdgeMaxSpeedAreHonouredOnTheTrueVehicle) {
  // e1 capped at 0.08 m/s; n2 asks for a quarter turn (the vehicle starts at heading 0), n4 for 0
  // again; e3 uncapped. Without theta a node keeps the free heading (the other tests).
  const double cap = 0.08;
  json e1 = edge("e1", 1, "n0", "n2");
  e1[v3() ? "maximumSpeed" : "maxSpeed"] = cap;
  fleet_->send("order", order("o1", 0,
                              {node("n0", 0, -1.6, -1.1), node("n2", 2, -0.9, -1.1, true, 1.5708),
                               node("n4", 4, -0.9, -0.5, true, 0.0)},
                              {e1, edge("e3", 3, "n2", "n4")}));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) { return s["orderId"] == "o1" && idle_at(s, "n4"); }, 40))
      << fleet_->state().dump();
  expect_at(-0.9, -0.5, 0.0, 0.01, 0.02, "n4");
  // The true vehicle: on e1 (before it first comes within 10 mm of n2) never faster than the cap
  // (+ 10 % tracking), but near it (the cap binds, not something else); at n2 (its closest
  // approach) the heading n2 asks for, within allowedDeviationTheta; on e3 faster than the cap.
  const auto truth = rig_->truth();
  const Vec2 n2{-900, -1100};
  std::size_t closest = 0;
  for (std::size_t i = 0; i < truth.size(); ++i)
    if ((truth[i].pose.position() - n2).norm() < (truth[closest].pose.position() - n2).norm())
      closest = i;
  std::size_t reach = closest;
  for (std::size_t i = 0; i < truth.size(); ++i)
    if ((truth[i].pose.position() - n2).norm() < 10.0) {
      reach = i;
      break;
    }
  double fastest_e1 = 0, fastest_e3 = 0;
  for (std::size_t i = 0; i < truth.size(); ++i)
    (i < reach ? fastest_e1 : fastest_e3) =
        std::max(i < reach ? fastest_e1 : fastest_e3, true_speed(truth[i]));
  EXPECT_LE(fastest_e1, cap * 1000 * 1.1) << "mm/s on the capped edge";
  EXPECT_GE(fastest_e1, cap * 1000 * 0.8) << "mm/s on the capped edge";
  EXPECT_GT(fastest_e3, cap * 1000 * 1.5) << "mm/s on the uncapped edge";
  EXPECT_LE((truth[closest].pose.position() - n2).norm(), 10.0) << "mm from n2";
  EXPECT_LE(std::abs(angle_diff(truth[closest].pose.phi, 1.5708)), 0.02) << "rad at n2";
  RecordProperty("fastest_on_capped_edge_mm_s", static_cast<int>(fastest_e1));
  RecordProperty("heading_error_at_n2_mrad",
                 static_cast<int>(1000 * std::abs(angle_diff(truth[closest].pose.phi, 1.5708))));
  // A theta equal to the heading needs no turn: such a node is passed without a stop.
  fleet_->send("order", order("o2", 0,
                              {node("n4", 0, -0.9, -0.5), node("n6", 2, -1.3, -0.5, true, 0.0),
                               node("n8", 4, -1.6, -0.8, true, 0.0)},
                              {edge("e5", 1, "n4", "n6"), edge("e7", 3, "n6", "n8")}));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) { return s["orderId"] == "o2" && idle_at(s, "n8"); }, 40))
      << fleet_->state().dump();
  expect_at(-1.6, -0.8, 0.0, 0.01, 0.02, "n8");
  double slowest_n6 = 1e9;
  for (const auto& t : rig_->truth())
    if (t.t > truth.back().t && (t.pose.position() - Vec2{-1300, -500}).norm() < 50)
      slowest_n6 = std::min(slowest_n6, true_speed(t));
  EXPECT_GT(slowest_n6, 30.0) << "mm/s at n6";
}

TEST_P(Vda, AnUpdateExtendsTheOrderWithoutAStopAtTheStitchingNode) {
  fleet_->send("order", order("o1", 0,
                              {node("n0", 0, -1.6, -1.1), node("n2", 2, -0.9, -1.1),
                               node("n4", 4, -0.9, -0.5, false)},
                              {edge("e1", 1, "n0", "n2"), edge("e3", 3, "n2", "n4", false)}));
  ASSERT_TRUE(fleet_->wait_state([](const json& s) { return s["driving"].get<bool>(); }, 10));
  const auto& ns = fleet_->state()["nodeStates"];
  ASSERT_EQ(ns.size(), 2u);
  EXPECT_FALSE(ns[1]["released"].get<bool>());  // the horizon is reported, unreleased
  // A new order while driving is refused; the vehicle keeps driving.
  fleet_->send("order", order("other", 0, {node("m0", 0, -1.6, -1.1)}, json::array()));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) { return has_error(s, err("orderUpdateError", "INVALID_ORDER")); }, 5));
  EXPECT_EQ(fleet_->state()["orderId"], "o1");
  fleet_->send("order", order("o1", 1,
                              {node("n2", 2, -0.9, -1.1), node("n4", 4, -0.9, -0.5),
                               node("n6", 6, -1.6, -0.5, true, 3.1416)},
                              {edge("e3", 3, "n2", "n4"), edge("e5", 5, "n4", "n6")}));
  ASSERT_TRUE(fleet_->wait_state([](const json& s) { return s["orderUpdateId"] == 1; }, 5));
  // An outdated update is refused and changes nothing.
  fleet_->send("order", order("o1", 0, {node("n2", 2, -0.9, -1.1)}, json::array()));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) { return has_error(s, err("orderUpdateError", "OUTDATED_ORDER_UPDATE")); },
      5));
  ASSERT_TRUE(fleet_->wait_state([&](const json& s) { return idle_at(s, "n6"); }, 40))
      << fleet_->state().dump();
  expect_at(-1.6, -0.5, 3.1416, 0.01, 0.02, "n6");
  // No stop at the stitching node n2 (nor at n4): the true speed near them stayed up.
  double slowest_n2 = 1e9, slowest_n4 = 1e9;
  for (const auto& t : rig_->truth()) {
    if ((t.pose.position() - Vec2{-900, -1100}).norm() < 150)
      slowest_n2 = std::min(slowest_n2, true_speed(t));
    if ((t.pose.position() - Vec2{-900, -500}).norm() < 150)
      slowest_n4 = std::min(slowest_n4, true_speed(t));
  }
  EXPECT_GT(slowest_n2, 30.0) << "mm/s";
  EXPECT_GT(slowest_n4, 30.0) << "mm/s";
  RecordProperty("slowest_at_stitch_mm_s", static_cast<int>(slowest_n2));
}

TEST_P(Vda, CancelOrderStopsTheVehicleAtOnce) {
  fleet_->send("order", order("o1", 0,
                              {node("n0", 0, -1.6, -1.1), node("n2", 2, -0.9, -1.1),
                               node("n4", 4, -0.9, -0.5)},
                              {edge("e1", 1, "n0", "n2"), edge("e3", 3, "n2", "n4")}));
  ASSERT_TRUE(fleet_->wait_state([](const json& s) { return s["driving"].get<bool>(); }, 10));
  // At cruising speed (the scene's 200 mm/s), so that stopping at once is measurable.
  ASSERT_TRUE(rig_->wait_for(
      [&](const service::ServiceState&) { return true_speed(rig_->last_truth()) > 150.0; }, 10));
  const double x_cancel = rig_->last_truth().pose.x;
  fleet_->send("instantActions", instant("c1", "cancelOrder"));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) {
        return action_status(s, v3(), "c1") == "FINISHED" && !s["driving"].get<bool>();
      },
      10))
      << fleet_->state().dump();
  EXPECT_TRUE(fleet_->state()["nodeStates"].empty());
  // The wheels come to rest within a motor lag or two, well before the first node (not driven
  // on to it).
  const double tc = rig_->state()->t;
  EXPECT_TRUE(rig_->wait_for(
      [&](const service::ServiceState& s) {
        return true_speed(rig_->last_truth()) < 0.5 || s.t > tc + 1.0;
      },
      2));
  const TruthSample t = rig_->last_truth();
  EXPECT_LT(true_speed(t), 0.5);
  EXPECT_LE(t.t - tc, 1.0) << "s to come to rest after the order was cancelled";
  EXPECT_LT(t.pose.x, -950.0);
  // Braking at the scene's 150 mm/s^2 from <= 200 mm/s needs <= 133 mm (+ the motor lag).
  EXPECT_LT(t.pose.x - x_cancel, 180.0) << "mm travelled after cancelOrder";
  RecordProperty("travel_after_cancel_mm", static_cast<int>(t.pose.x - x_cancel));
  // Nothing left to cancel: an error.
  fleet_->send("instantActions", instant("c2", "cancelOrder"));
  EXPECT_TRUE(fleet_->wait_state(
      [&](const json& s) {
        return action_status(s, v3(), "c2") == "FAILED" &&
               has_error(s, err("noOrderToCancel", "NO_ORDER_TO_CANCEL"));
      },
      5));
}

TEST_P(Vda, PauseHoldsTheVehicleAndResumeFinishesTheOrder) {
  fleet_->send("order", order("o1", 0,
                              {node("n0", 0, -1.6, -1.1), node("n2", 2, -0.9, -1.1),
                               node("n4", 4, -0.9, -0.5)},
                              {edge("e1", 1, "n0", "n2"), edge("e3", 3, "n2", "n4")}));
  ASSERT_TRUE(fleet_->wait_state([](const json& s) { return s["driving"].get<bool>(); }, 10));
  fleet_->send("instantActions", instant("p1", "startPause"));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) {
        return s["paused"].get<bool>() && !s["driving"].get<bool>() &&
               action_status(s, v3(), "p1") == "FINISHED";
      },
      10));
  const Pose2 held = rig_->last_truth().pose;
  // Held for a while (state updates keep coming), then resumed.
  ASSERT_TRUE(fleet_->wait(
      [](const std::string& leaf, const json&) { return leaf == "visualization"; }, 2));
  const double rs = rig_->state()->t;
  ASSERT_TRUE(rig_->wait_for([&](const service::ServiceState& s) { return s.t > rs + 1.0; }, 5));
  EXPECT_LT((rig_->last_truth().pose.position() - held.position()).norm(), 3.0);
  // An update while paused does not start the vehicle; it is taken with stopPause.
  fleet_->send("order", order("o1", 1, {node("n4", 4, -0.9, -0.5), node("n6", 6, -1.6, -0.5)},
                              {edge("e5", 5, "n4", "n6")}));
  ASSERT_TRUE(fleet_->wait(
      [](const std::string& leaf, const json&) { return leaf == "visualization"; }, 2));
  const double rs2 = rig_->state()->t;
  ASSERT_TRUE(rig_->wait_for([&](const service::ServiceState& s) { return s.t > rs2 + 0.5; }, 5));
  EXPECT_LT((rig_->last_truth().pose.position() - held.position()).norm(), 3.0);
  EXPECT_EQ(fleet_->state()["orderUpdateId"], 0);
  // What is invalid is answered at once, also while paused: another order (o1 is active).
  fleet_->send("order", order("o7", 0, {node("n0", 0, -1.6, -1.1)}, json::array()));
  ASSERT_TRUE(fleet_->wait_state(
      [](const json& s) { return references_order(s, "o7") && s["paused"].get<bool>(); }, 5))
      << "a new order while paused got no answer: " << fleet_->state().dump();
  EXPECT_EQ(fleet_->state()["orderUpdateId"], 0);
  EXPECT_LT((rig_->last_truth().pose.position() - held.position()).norm(), 3.0);
  fleet_->send("instantActions", instant("p2", "stopPause"));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) {
        return !s["paused"].get<bool>() && s["orderUpdateId"] == 1 && idle_at(s, "n6");
      },
      30))
      << fleet_->state().dump();
  expect_at(-1.6, -0.5, 0.0, 0.01, 0.02, "n6");
}

TEST_P(Vda, BrokenOrUnreachableOrdersAreRejectedWithoutMotion) {
  const Pose2 before = rig_->last_truth().pose;
  // Sequence ids that do not alternate.
  fleet_->send("order", order("bad", 0, {node("n0", 0, -1.6, -1.1), node("n2", 3, -0.9, -1.1)},
                              {edge("e1", 1, "n0", "n2")}));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) { return has_error(s, err("orderError", "INVALID_ORDER")); }, 5));
  // A node inside the wall.
  fleet_->send("order", order("wall", 0, {node("n0", 0, -1.6, -1.1), node("n2", 2, -0.1, -1.0)},
                              {edge("e1", 1, "n0", "n2")}));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) { return has_error(s, err("noRouteError", "NODE_UNREACHABLE")); }, 5));
  bool names_node = false;
  for (const auto& e : fleet_->state()["errors"])
    for (const auto& r : e.value("errorReferences", json::array()))
      names_node = names_node || (r["referenceKey"] == "nodeId" && r["referenceValue"] == "n2");
  EXPECT_TRUE(names_node);
  // A tolerance tighter than the vehicle's 5 mm, on the decision point or on a node passed at
  // speed: refused, naming the node.
  for (const std::string at : {"n2", "n4"}) {
    json nodes = {node("n0", 0, -1.6, -1.1), node("n2", 2, -0.9, -1.1), node("n4", 4, -0.9, -0.5)};
    for (auto& n : nodes)
      if (n["nodeId"] == at)
        n["nodePosition"]["allowedDeviationXY"] =
            v3() ? json{{"a", 0.002}, {"b", 0.002}, {"theta", 0.0}} : json(0.002);
    fleet_->send("order", order("tight-" + at, 0, nodes,
                                {edge("e1", 1, "n0", "n2"), edge("e3", 3, "n2", "n4")}));
    ASSERT_TRUE(fleet_->wait_state(
        [&](const json& s) {
          for (const auto& e : s["errors"])
            if (e["errorType"] == err("unsupportedActionError", "UNSUPPORTED_PARAMETER"))
              for (const auto& r : e.value("errorReferences", json::array()))
                if (r["referenceKey"] == "nodeId" && r["referenceValue"] == at) return true;
          return false;
        },
        5))
        << at;
  }
  EXPECT_EQ(fleet_->state()["orderId"], "");  // none accepted
  const double rs = rig_->state()->t;
  ASSERT_TRUE(rig_->wait_for([&](const service::ServiceState& s) { return s.t > rs + 0.5; }, 5));
  for (const auto& t : rig_->truth())
    EXPECT_LT((t.pose.position() - before.position()).norm(), 2.0);
}

TEST_P(Vda, EveryRejectedOrderIsAnsweredAtOnceEvenWithTheErrorListFull) {
  // The state keeps the last 16 errors; the 17th rejection must still be published at once
  // (not at the 30 s period at rest): an unanswered order is an unbounded wait for the fleet.
  for (int i = 0; i < 20; ++i) {
    const std::string id = "wall-" + std::to_string(i);
    fleet_->send("order", order(id, 0, {node("n0", 0, -1.6, -1.1), node("n2", 2, -0.1, -1.0)},
                                {edge("e1", 1, "n0", "n2")}));
    ASSERT_TRUE(fleet_->wait_state([&](const json& s) { return references_order(s, id); }, 5))
        << "order " << id << " got no answer: " << fleet_->state().dump();
    EXPECT_EQ(fleet_->state()["orderId"], "");
  }
  // And an accepted order after them is acknowledged and clears them.
  fleet_->send("order", order("o1", 0, {node("n0", 0, -1.6, -1.1)}, json::array()));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) { return s["orderId"] == "o1" && s["errors"].empty(); }, 5))
      << fleet_->state().dump();
}

TEST_P(Vda, EstopIsTheSafetyStateAndAFatalError) {
  fleet_->send("order", order("o1", 0, {node("n0", 0, -1.6, -1.1), node("n2", 2, -0.9, -1.1)},
                              {edge("e1", 1, "n0", "n2")}));
  ASSERT_TRUE(fleet_->wait_state([](const json& s) { return s["driving"].get<bool>(); }, 10));
  ASSERT_TRUE(rig_->svc().estop().ok());  // the operator's E-stop (HTTP API)
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) {
        return s["safetyState"][v3() ? "activeEmergencyStop" : "eStop"] == "REMOTE" &&
               has_error(s, v3() ? "EMERGENCY_STOP" : "emergencyStop") && !s["driving"].get<bool>();
      },
      5))
      << fleet_->state().dump();
  bool fatal = false;
  for (const auto& e : fleet_->state()["errors"]) fatal = fatal || e["errorLevel"] == "FATAL";
  EXPECT_TRUE(fatal);
  // The order ended with the E-stop: nothing left to drive, and no new order is taken.
  ASSERT_TRUE(fleet_->wait_state([](const json& s) { return s["nodeStates"].empty(); }, 5));
  fleet_->send("order", order("o2", 0, {node("n0", 0, -1.6, -1.1), node("n2", 2, -0.9, -1.1)},
                              {edge("e1", 1, "n0", "n2")}));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) { return has_error(s, err("orderError", "INVALID_ORDER")); }, 5));
  EXPECT_EQ(fleet_->state()["orderId"], "o1");
}

INSTANTIATE_TEST_SUITE_P(Versions, Vda, ::testing::Values(Version::k2_1, Version::k3_0),
                         [](const auto& i) { return i.param == Version::k2_1 ? "v2_1" : "v3_0"; });

// A box (unknown to the planner) stands for good in the only corridor: the vehicle's sonars
// stop it and it stays blocked. The fleet sees that (fieldViolation), and every order it sends
// meanwhile is still answered at once; cancelOrder ends the blocked order.
class VdaBlocked : public Vda {
 protected:
  [[nodiscard]] std::string scene_name() const override { return "dynamic/never-opens"; }
};

TEST_P(VdaBlocked, ABlockedVehicleShowsTheFieldViolationAndAnswersEveryOrder) {
  fleet_->send("order", order("o1", 0, {node("n0", 0, -2.2, 0.0), node("n2", 2, 2.2, 0.0)},
                              {edge("e1", 1, "n0", "n2")}));
  ASSERT_TRUE(fleet_->wait_state(
      [](const json& s) {
        return s["orderId"] == "o1" && s["safetyState"]["fieldViolation"].get<bool>();
      },
      30))
      << fleet_->state().dump();
  EXPECT_LT(rig_->last_truth().pose.x, -300.0 - 275.0) << "stopped before the box";
  // Held before the box, it is not driving (the hold's small corrections do not count): no
  // state over 2 s (16 s simulated, inside the 60 s the way is retried) says so while the true
  // vehicle rests there (neither moving nor turning: the heading sweep may turn it, and a retry
  // may move it). (It flipped: 2 of the first 5 said driving.) A state that says driving just as
  // a turn or retry begins finds the true vehicle still at rest (its command leads the motion; 1
  // of 24 ASan runs): it counts unless the vehicle clearly moves within the next 0.5 s (a
  // retry drives at 100+ mm/s, a turn at ~0.5 rad/s; the hold's corrections stay below 10 mm/s).
  const auto at_rest = [](const TruthSample& t) {
    return true_speed(t) < 5.0 && std::abs(t.twist.omega) < 0.01;
  };
  const auto clearly_moving = [](const TruthSample& t) {
    return true_speed(t) > 20.0 || std::abs(t.twist.omega) > 0.05;
  };
  std::vector<double> said_driving_at_rest;  // the true time of each such state
  fleet_->wait_state(
      [&](const json& s) {
        const TruthSample t = rig_->last_truth();
        if (s["safetyState"]["fieldViolation"].get<bool>() && at_rest(t) &&
            s["driving"].get<bool>())
          said_driving_at_rest.push_back(t.t);
        return false;
      },
      2);
  const auto truth = rig_->truth();
  int held_driving = 0;
  for (const double t0 : said_driving_at_rest) {
    const bool began_moving = std::any_of(truth.begin(), truth.end(), [&](const TruthSample& t) {
      return t.t >= t0 && t.t <= t0 + 0.5 && clearly_moving(t);
    });
    held_driving += began_moving ? 0 : 1;
  }
  EXPECT_EQ(held_driving, 0) << "of " << said_driving_at_rest.size()
                             << " states that said driving at rest";
  EXPECT_FALSE(fleet_->state()["driving"].get<bool>()) << fleet_->state().dump();
  for (int i = 0; i < 3; ++i) {
    const std::string id = "o" + std::to_string(i + 2);
    fleet_->send("order", order(id, 0, {node("n0", 0, -2.2, 0.0)}, json::array()));
    ASSERT_TRUE(fleet_->wait_state([&](const json& s) { return references_order(s, id); }, 5))
        << "order " << id << " to the blocked vehicle got no answer: " << fleet_->state().dump();
    EXPECT_EQ(fleet_->state()["orderId"], "o1");
  }
  fleet_->send("instantActions", instant("c1", "cancelOrder"));
  ASSERT_TRUE(fleet_->wait_state(
      [&](const json& s) {
        return action_status(s, v3(), "c1") == "FINISHED" && s["nodeStates"].empty() &&
               !s["driving"].get<bool>();
      },
      10))
      << fleet_->state().dump();
  // Idle again: a new order is taken.
  const Pose2 here = rig_->state()->pose;
  fleet_->send("order",
               order("o9", 0, {node("n0", 0, here.x / 1000, here.y / 1000)}, json::array()));
  ASSERT_TRUE(fleet_->wait_state([](const json& s) { return s["orderId"] == "o9"; }, 5))
      << fleet_->state().dump();
}

INSTANTIATE_TEST_SUITE_P(Versions, VdaBlocked, ::testing::Values(Version::k2_1, Version::k3_0),
                         [](const auto& i) { return i.param == Version::k2_1 ? "v2_1" : "v3_0"; });

// The last will: a `mecanum serve` child killed with SIGKILL leaves CONNECTIONBROKEN behind.
class VdaProcess : public ::testing::TestWithParam<Version> {};

TEST_P(VdaProcess, LastWillAfterKill9AndOfflineAfterSigterm) {
  MosquittoBroker broker;
  ASSERT_NE(broker.port(), 0) << broker.error();
  const bool v3 = GetParam() == Version::k3_0;
  const std::string prefix = v3 ? "vda5050/v3/acme/p1/" : "uagv/v2/acme/p1/";
  Fleet fleet(broker.port(), prefix, v3);
  auto spawn = [&] {
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string url = fmt::format("mqtt://127.0.0.1:{}", broker.port());
      const std::string scene = std::string(MECANUM_SOURCE_DIR) + "/scenes/demo-hall.yaml";
      const int null = open("/dev/null", O_WRONLY);
      dup2(null, STDOUT_FILENO);
      execl(MECANUM_BIN, MECANUM_BIN, "serve", "--sim", "--scene", scene.c_str(), "--listen",
            "127.0.0.1:0", "--report", "/tmp/mecanum-vda-test-report", "--vda5050", url.c_str(),
            "--manufacturer", "acme", "--serial-number", "p1", "--vda-version", v3 ? "3.0" : "2.1",
            static_cast<char*>(nullptr));
      _exit(127);
    }
    return pid;
  };
  auto connection_is = [&](const std::string& want) {
    return fleet.wait(
        [&](const std::string& leaf, const json& j) {
          const json& m = j.contains("retained") ? j["msg"] : j;
          return leaf == "connection" && m["connectionState"] == want;
        },
        20);
  };
  pid_t pid = spawn();
  ASSERT_TRUE(connection_is("ONLINE"));
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  EXPECT_TRUE(connection_is(v3 ? "CONNECTION_BROKEN" : "CONNECTIONBROKEN"));
  pid = spawn();
  ASSERT_TRUE(connection_is("ONLINE"));
  kill(pid, SIGTERM);
  EXPECT_TRUE(connection_is("OFFLINE"));
  int status = 0;
  waitpid(pid, &status, 0);
  // Retained: a client arriving now still learns that the vehicle went offline.
  Fleet late(broker.port(), prefix, v3);
  EXPECT_TRUE(late.wait(
      [&](const std::string& leaf, const json& j) {
        return leaf == "connection" && j.contains("retained") &&
               j["msg"]["connectionState"] == "OFFLINE";
      },
      5));
}

INSTANTIATE_TEST_SUITE_P(Versions, VdaProcess, ::testing::Values(Version::k2_1, Version::k3_0),
                         [](const auto& i) { return i.param == Version::k2_1 ? "v2_1" : "v3_0"; });

}  // namespace
