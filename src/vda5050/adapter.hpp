#pragma once
// The VDA 5050 front end of the vehicle service (versions 2.1 and 3.0 over
// MQTT). Like the HTTP API it holds no driving logic: an order's released
// nodes become one engine mission (via points = the base nodes, goal = the
// last released node, where the vehicle stops: the decision point), instant
// actions become engine commands, and the engine's state becomes VDA 5050
// state, visualization and connection messages. It runs on its own thread;
// the control loop never waits on it or on MQTT (commands go through the
// service's bounded queue, state is read from its snapshots).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/result.hpp"
#include "io/mqtt_client.hpp"
#include "service/vehicle_service.hpp"
#include "vda5050/order.hpp"
#include "vda5050/protocol.hpp"

namespace mecanum::vda5050 {

struct AdapterConfig {
  Version version = Version::k2_1;
  std::string host = "127.0.0.1";
  int port = 1883;
  std::string manufacturer = "mecanum", serial = "1";
  std::string interface_name;  ///< empty: the version's default (uagv / vda5050)
  std::string map_id = "hall";
  double state_period = 30.0;         ///< s between states at rest
  double state_period_driving = 1.0;  ///< s between states while driving
  double visualization_period = 0.1;  ///< s; 0 = none
  /// Within this of an order's first node, the vehicle counts as standing on it (m);
  /// an order's allowedDeviationXY widens it.
  double first_node_radius = 0.05;
  int keepalive_s = 10;
  Limits limits;
};

/// "mqtt://HOST:PORT" -> host, port (or an error naming the URL).
Result<std::pair<std::string, int>> parse_mqtt_url(const std::string& url);

/// The adapter settings every front end takes from its command line: the broker
/// URL, the version ("2.1" or "3.0"), the manufacturer and the map id (or the URL's error).
Result<AdapterConfig> adapter_config(const std::string& url, const std::string& version,
                                     const std::string& manufacturer, const std::string& map_id);

class VdaAdapter {
 public:
  VdaAdapter(service::VehicleService& svc, AdapterConfig cfg);
  ~VdaAdapter();
  VdaAdapter(const VdaAdapter&) = delete;
  VdaAdapter& operator=(const VdaAdapter&) = delete;

  /// Connects (last will CONNECTIONBROKEN), publishes ONLINE, the factsheet and a state,
  /// and starts the adapter thread.
  Result<bool> start();
  /// Publishes OFFLINE, disconnects gracefully, joins the thread. Bounded; idempotent.
  void stop();

  /// interfaceName/majorVersion/manufacturer/serialNumber/<leaf>
  [[nodiscard]] std::string topic(const std::string& leaf) const;
  [[nodiscard]] std::uint64_t states_published() const { return states_published_; }

 private:
  struct ActionRecord {
    std::string id, type, status, result;
    bool instant = true;
  };
  struct Target {
    std::string node_id;
    std::int64_t sequence = 0;
  };

  void run();
  void handle(const io::MqttMessage& m);
  void on_order(const std::string& payload);
  void on_instant_actions(const std::string& payload);
  void instant(const InstantAction& a);
  /// Node progress, mission outcome, pending actions, from a new snapshot.
  void track(const service::ServiceState& s);
  void traverse(const std::string& node_id, std::int64_t sequence);
  /// Starts the engine mission for the next untraversed base nodes; an error when the engine
  /// refuses.
  std::optional<VdaError> drive_base(const service::ServiceState& s);
  [[nodiscard]] bool order_active() const;
  void add_error(VdaError e);
  void set_action(const std::string& id, const std::string& type, const std::string& status,
                  const std::string& result = {}, bool instant = true);

  /// What a state reports that the fleet must see at once when it changes.
  [[nodiscard]] std::string change_signature(const service::ServiceState& s) const;
  void publish_state();
  void publish_visualization(const service::ServiceState& s);
  void publish_factsheet();
  void publish(const std::string& leaf, nlohmann::json j, int qos, bool retain);
  nlohmann::json header(const std::string& leaf);
  [[nodiscard]] std::string connection_payload(const char* state, std::int64_t header_id) const;

  service::VehicleService& svc_;
  AdapterConfig cfg_;
  const Vocabulary& w_;
  std::string prefix_;
  std::unique_ptr<io::MqttClient> mqtt_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  bool started_ = false;
  std::map<std::string, std::int64_t> header_ids_;  ///< per topic
  std::atomic<std::uint64_t> states_published_{0};
  std::int64_t last_state_header_ = 0;

  // ---- the order, as VDA 5050 sees it (adapter thread only)
  std::string order_id_;
  std::int64_t update_id_ = 0;
  std::vector<OrderNode> nodes_;  ///< not yet traversed (base, then horizon)
  std::vector<OrderEdge> edges_;  ///< not yet traversed
  std::string last_node_id_;
  std::int64_t last_node_sequence_ = 0;
  OrderNode last_base_;           ///< the decision point of the current order (stitching node)
  std::uint64_t mission_id_ = 0;  ///< the engine mission driving the base (0: none)
  std::vector<Target> targets_;   ///< the base nodes left to drive, in order
  std::size_t targets_done_ = 0;
  /// The engine mission drives targets_[mission_first_, mission_end_): a node with a theta
  /// the vehicle must turn to ends a mission (see drive_base), the next one follows.
  std::size_t mission_first_ = 0, mission_end_ = 0;
  bool paused_ = false;
  /// An order that arrived while paused: taken when the pause ends (a paused vehicle does not
  /// start).
  std::optional<std::string> deferred_order_;
  std::vector<ActionRecord> actions_;
  std::optional<std::string> cancel_action_;  ///< cancelOrder waiting for the vehicle to stop
  std::optional<std::string> pause_action_;   ///< startPause waiting for the vehicle to stop
  std::vector<VdaError> errors_;              ///< the adapter's own (order/action) errors
  std::uint64_t errors_added_ = 0;            ///< ever (the list keeps the last kMaxErrors)
  bool answer_due_ = false;  ///< an order or instant action arrived: a state answers it

  // ---- change detection and timers
  std::string last_signature_;
  std::chrono::steady_clock::time_point next_state_{}, next_vis_{};
  std::shared_ptr<const service::ServiceState> snapshot_;
};

/// The factsheet of this vehicle for `v` (from the scene and the engine's limits).
nlohmann::json factsheet_body(Version v, const Scene& scene, const Limits& limits,
                              double state_period, double visualization_period);

}  // namespace mecanum::vda5050
