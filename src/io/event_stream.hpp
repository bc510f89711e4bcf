#pragma once
// A broadcast hub for server-sent events (text/event-stream): the application
// publishes from any thread, every open stream sends the newest message.
//
// Latest-wins: a client that is slower than the publisher skips to the newest
// message instead of building a backlog, so memory is one message however many
// clients there are and however slow they read, and publish() never waits for
// a client (a state push at 20 Hz is only useful when it is fresh). Streams are
// counted against max_streams (beyond it the transport answers 503), a comment
// line is sent after `heartbeat` of silence so a vanished client is noticed by
// a failing write, and close() ends every stream at its next wake-up.
//
// This file knows nothing of HTTP or sockets: io/http_server serves a hub on a
// route and hands serve() a write function for the connection.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

namespace mecanum::io {

struct EventStreamOptions {
  std::size_t max_streams = 64;               ///< open streams; one more gets 503
  std::chrono::milliseconds heartbeat{2000};  ///< silence before a ": heartbeat" comment
  std::chrono::milliseconds retry{1000};      ///< reconnect delay the browser is told
};

class EventStream {
 public:
  /// A reserved stream; releases its place when destroyed.
  class Slot {
   public:
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    ~Slot();

   private:
    friend class EventStream;
    explicit Slot(EventStream& hub) : hub_(hub) {}
    EventStream& hub_;
  };

  explicit EventStream(EventStreamOptions options = {});
  EventStream(const EventStream&) = delete;
  EventStream& operator=(const EventStream&) = delete;

  /// Any thread, never blocks on clients: formats `data` once as one event
  /// (a "data:" line per line of `data`, with an increasing "id:") and wakes
  /// the streams; each sends it unless a newer one arrives first.
  void publish(std::string_view data);
  /// Ends every open stream (each returns from serve() promptly) and refuses
  /// new ones. Idempotent.
  void close();

  /// A place for one more stream, or none when max_streams are open or the hub
  /// is closed.
  std::unique_ptr<Slot> acquire();
  /// Serves one client until it is gone (`write` returned false: returns false)
  /// or the hub is closed (returns true). Sends the retry hint and a
  /// ": connected" comment first (a readiness signal), then the newest message
  /// if there is one, then every newer one and heartbeats. Blocks the caller.
  bool serve(const Slot& slot, const std::function<bool(std::string_view)>& write);

  [[nodiscard]] std::size_t open_streams() const { return open_; }
  [[nodiscard]] std::uint64_t published() const;
  [[nodiscard]] const EventStreamOptions& options() const { return options_; }

 private:
  const EventStreamOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::shared_ptr<const std::string> latest_;  // formatted event, shared by all senders
  std::uint64_t seq_ = 0;
  bool closed_ = false;
  std::atomic<std::size_t> open_{0};
};

}  // namespace mecanum::io
