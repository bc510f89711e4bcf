#pragma once
// A small MQTT client over libmosquitto: the only code of the VDA 5050 front
// end that touches sockets. libmosquitto's own network thread does the I/O;
// publish() only queues (never blocks on the network), received messages go
// into a bounded queue that the caller drains with a bounded wait. After a
// lost connection libmosquitto reconnects by itself; subscriptions and the
// "birth" message (VDA 5050: connection ONLINE) are sent again on every connect.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"

struct mosquitto;
struct mosquitto_message;

namespace mecanum::io {

struct MqttMessage {
  std::string topic, payload;
  bool retained = false;
};

struct MqttPublication {
  std::string topic, payload;
  int qos = 0;
  bool retain = false;
};

struct MqttOptions {
  std::string host = "127.0.0.1";
  int port = 1883;
  std::string client_id;
  int keepalive_s = 10;  ///< the broker publishes the last will ~1.5 keepalives after silence
  std::optional<MqttPublication> will;
  std::optional<MqttPublication> birth;    ///< published after every (re)connect
  std::vector<std::string> subscriptions;  ///< QoS 0, subscribed after every (re)connect
  std::size_t max_queue = 256;             ///< received messages kept; beyond, the oldest drop
  std::size_t max_payload = 1 << 20;       ///< bytes; larger messages are dropped (counted)
  double connect_timeout_s = 5.0;
};

class MqttClient {
 public:
  /// Connects and waits (bounded) for the broker's CONNACK and the acknowledgement of every
  /// subscription, so nothing published after this returns can be missed.
  static Result<std::unique_ptr<MqttClient>> connect(const MqttOptions& opts);
  ~MqttClient();
  MqttClient(const MqttClient&) = delete;
  MqttClient& operator=(const MqttClient&) = delete;

  /// Queues a message for the network thread; false when libmosquitto refuses it
  /// (not connected, out of memory, payload too large). Never blocks on the network.
  bool publish(const MqttPublication& p);
  /// The next received message, waiting at most `timeout`.
  std::optional<MqttMessage> next(std::chrono::microseconds timeout);
  [[nodiscard]] bool connected() const;
  /// Messages dropped (queue full or too large) since the start.
  [[nodiscard]] std::uint64_t dropped() const;
  /// Graceful end: `last` (e.g. connection OFFLINE) is published and awaited
  /// (at most `timeout`), then DISCONNECT, so the broker does not send the will.
  void disconnect(const std::optional<MqttPublication>& last, std::chrono::milliseconds timeout);

 private:
  explicit MqttClient(MqttOptions opts);
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_disconnect(mosquitto*, void* self, int rc);
  static void on_message(mosquitto*, void* self, const mosquitto_message* m);
  static void on_publish(mosquitto*, void* self, int mid);
  static void on_subscribe(mosquitto*, void* self, int mid, int qos_count, const int* granted);

  MqttOptions opts_;
  mosquitto* mosq_ = nullptr;
  bool loop_started_ = false;
  mutable std::mutex mutex_;  ///< guards the fields below (never held across network calls)
  std::condition_variable cv_;
  std::deque<MqttMessage> queue_;
  bool connected_ = false;
  int connack_ = -1;         ///< -1: none yet
  std::size_t subacks_ = 0;  ///< subscriptions the broker confirmed since the last connect
  std::uint64_t dropped_ = 0;
  std::deque<int> completed_;  ///< message ids the network thread finished (the last few)
};

}  // namespace mecanum::io
