#include "io/mqtt_client.hpp"

#include <mosquitto.h>

#include <algorithm>

#include <fmt/format.h>

namespace mecanum::io {
namespace {

void library_init() {
  // mosquitto_lib_init is not thread-safe; once per process, never cleaned up
  // (other clients may still live while one is destroyed).
  static const int once = mosquitto_lib_init();
  (void)once;
}

}  // namespace

MqttClient::MqttClient(MqttOptions opts) : opts_(std::move(opts)) {}

Result<std::unique_ptr<MqttClient>> MqttClient::connect(const MqttOptions& opts) {
  library_init();
  std::unique_ptr<MqttClient> c(new MqttClient(opts));
  c->mosq_ =
      mosquitto_new(opts.client_id.empty() ? nullptr : opts.client_id.c_str(), true, c.get());
  if (!c->mosq_) return Result<std::unique_ptr<MqttClient>>::fail("mqtt: cannot create a client");
  mosquitto_int_option(c->mosq_, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  // Small messages at 10 Hz: Nagle's algorithm with delayed ACKs would hold each one ~40 ms.
  mosquitto_int_option(c->mosq_, MOSQ_OPT_TCP_NODELAY, 1);
  mosquitto_connect_callback_set(c->mosq_, &MqttClient::on_connect);
  mosquitto_disconnect_callback_set(c->mosq_, &MqttClient::on_disconnect);
  mosquitto_message_callback_set(c->mosq_, &MqttClient::on_message);
  mosquitto_publish_callback_set(c->mosq_, &MqttClient::on_publish);
  mosquitto_subscribe_callback_set(c->mosq_, &MqttClient::on_subscribe);
  // Reconnect quickly after a broker restart, backing off to 5 s.
  mosquitto_reconnect_delay_set(c->mosq_, 1, 5, true);
  if (opts.will) {
    const auto& w = *opts.will;
    if (mosquitto_will_set(c->mosq_, w.topic.c_str(), static_cast<int>(w.payload.size()),
                           w.payload.data(), w.qos, w.retain) != MOSQ_ERR_SUCCESS)
      return Result<std::unique_ptr<MqttClient>>::fail("mqtt: invalid last will");
  }
  // Non-blocking connect: the network thread does the handshake, we wait for CONNACK.
  int rc = mosquitto_connect_async(c->mosq_, opts.host.c_str(), opts.port, opts.keepalive_s);
  if (rc != MOSQ_ERR_SUCCESS)
    return Result<std::unique_ptr<MqttClient>>::fail(fmt::format(
        "mqtt: cannot connect to {}:{}: {}", opts.host, opts.port, mosquitto_strerror(rc)));
  if (mosquitto_loop_start(c->mosq_) != MOSQ_ERR_SUCCESS)
    return Result<std::unique_ptr<MqttClient>>::fail("mqtt: cannot start the network thread");
  c->loop_started_ = true;
  std::unique_lock lock(c->mutex_);
  const bool answered =
      c->cv_.wait_for(lock, std::chrono::duration<double>(opts.connect_timeout_s), [&] {
        return c->connack_ > 0 || (c->connack_ == 0 && c->subacks_ >= opts.subscriptions.size());
      });
  if (!answered)
    return Result<std::unique_ptr<MqttClient>>::fail(
        fmt::format("mqtt: no answer from the broker at {}:{} within {} s", opts.host, opts.port,
                    opts.connect_timeout_s));
  if (c->connack_ != 0)
    return Result<std::unique_ptr<MqttClient>>::fail(fmt::format(
        "mqtt: the broker refused the connection: {}", mosquitto_connack_string(c->connack_)));
  lock.unlock();
  return Result<std::unique_ptr<MqttClient>>::ok(std::move(c));
}

MqttClient::~MqttClient() {
  if (mosq_) {
    if (loop_started_) {
      mosquitto_disconnect(mosq_);
      mosquitto_loop_stop(mosq_, true);
    }
    mosquitto_destroy(mosq_);
  }
}

void MqttClient::on_connect(mosquitto* m, void* self, int rc) {
  auto* c = static_cast<MqttClient*>(self);
  {
    std::lock_guard lock(c->mutex_);
    c->connack_ = rc;
    c->connected_ = rc == 0;
    c->subacks_ = 0;  // counted again from here (callbacks run on the one network thread)
  }
  if (rc == 0) {
    for (const auto& s : c->opts_.subscriptions) mosquitto_subscribe(m, nullptr, s.c_str(), 0);
    if (const auto& b = c->opts_.birth)
      mosquitto_publish(m, nullptr, b->topic.c_str(), static_cast<int>(b->payload.size()),
                        b->payload.data(), b->qos, b->retain);
  }
  c->cv_.notify_all();
}

void MqttClient::on_subscribe(mosquitto*, void* self, int, int, const int*) {
  auto* c = static_cast<MqttClient*>(self);
  {
    std::lock_guard lock(c->mutex_);
    ++c->subacks_;
  }
  c->cv_.notify_all();
}

void MqttClient::on_disconnect(mosquitto*, void* self, int) {
  auto* c = static_cast<MqttClient*>(self);
  std::lock_guard lock(c->mutex_);
  c->connected_ = false;
}

void MqttClient::on_message(mosquitto*, void* self, const mosquitto_message* m) {
  auto* c = static_cast<MqttClient*>(self);
  {
    std::lock_guard lock(c->mutex_);
    if (m->payloadlen < 0 || static_cast<std::size_t>(m->payloadlen) > c->opts_.max_payload) {
      ++c->dropped_;
      return;
    }
    if (c->queue_.size() >= c->opts_.max_queue) {
      c->queue_.pop_front();
      ++c->dropped_;
    }
    c->queue_.push_back(
        {m->topic ? m->topic : "",
         std::string(static_cast<const char*>(m->payload), static_cast<std::size_t>(m->payloadlen)),
         m->retain});
  }
  c->cv_.notify_all();
}

void MqttClient::on_publish(mosquitto*, void* self, int mid) {
  auto* c = static_cast<MqttClient*>(self);
  {
    std::lock_guard lock(c->mutex_);
    c->completed_.push_back(mid);
    if (c->completed_.size() > 64) c->completed_.pop_front();
  }
  c->cv_.notify_all();
}

bool MqttClient::publish(const MqttPublication& p) {
  return mosquitto_publish(mosq_, nullptr, p.topic.c_str(), static_cast<int>(p.payload.size()),
                           p.payload.data(), p.qos, p.retain) == MOSQ_ERR_SUCCESS;
}

std::optional<MqttMessage> MqttClient::next(std::chrono::microseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!cv_.wait_for(lock, timeout, [&] { return !queue_.empty(); })) return std::nullopt;
  MqttMessage m = std::move(queue_.front());
  queue_.pop_front();
  return m;
}

bool MqttClient::connected() const {
  std::lock_guard lock(mutex_);
  return connected_;
}

std::uint64_t MqttClient::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

void MqttClient::disconnect(const std::optional<MqttPublication>& last,
                            std::chrono::milliseconds timeout) {
  if (!mosq_ || !loop_started_) return;
  if (last) {
    int mid = -1;
    if (mosquitto_publish(mosq_, &mid, last->topic.c_str(), static_cast<int>(last->payload.size()),
                          last->payload.data(), last->qos, last->retain) == MOSQ_ERR_SUCCESS) {
      std::unique_lock lock(mutex_);
      // QoS 0 completes when written; QoS 1 when the broker acknowledged it.
      cv_.wait_for(lock, timeout, [&] {
        return !connected_ ||
               std::find(completed_.begin(), completed_.end(), mid) != completed_.end();
      });
    }
  }
  mosquitto_disconnect(mosq_);
  mosquitto_loop_stop(mosq_, false);
  loop_started_ = false;
}

}  // namespace mecanum::io
