#include "io/event_stream.hpp"

#include <fmt/format.h>

namespace mecanum::io {

namespace {

// One event in the text/event-stream format: the data split at line breaks
// (\n, \r\n or \r all end a line there), each line its own "data:" field.
std::string format_event(std::uint64_t id, std::string_view data) {
  std::string out = fmt::format("id: {}\n", id);
  out.reserve(out.size() + data.size() + 16);
  std::size_t begin = 0;
  for (;;) {
    const std::size_t end = data.find_first_of("\r\n", begin);
    out += "data: ";
    out.append(data.substr(begin, end == std::string_view::npos ? end : end - begin));
    out += '\n';
    if (end == std::string_view::npos) break;
    begin = end + ((data[end] == '\r' && end + 1 < data.size() && data[end + 1] == '\n') ? 2 : 1);
    if (begin >= data.size()) break;
  }
  out += '\n';
  return out;
}

constexpr std::string_view kHeartbeat = ": heartbeat\n\n";

}  // namespace

EventStream::Slot::~Slot() {
  hub_.open_.fetch_sub(1);
}

EventStream::EventStream(EventStreamOptions options) : options_(options) {}

void EventStream::publish(std::string_view data) {
  std::shared_ptr<const std::string> previous;  // freed outside the lock
  {
    // Formatted under the lock so ids increase in publishing order; senders
    // only hold the lock to copy a pointer, so this is short either way.
    std::lock_guard<std::mutex> lock(mutex_);
    previous = std::move(latest_);
    latest_ = std::make_shared<const std::string>(format_event(seq_ + 1, data));
    ++seq_;
  }
  changed_.notify_all();
}

void EventStream::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

std::unique_ptr<EventStream::Slot> EventStream::acquire() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return nullptr;
  }
  std::size_t n = open_.load();
  do {
    if (n >= options_.max_streams) return nullptr;
  } while (!open_.compare_exchange_weak(n, n + 1));
  return std::unique_ptr<Slot>(new Slot(*this));
}

bool EventStream::serve(const Slot& /*slot: proof of a reserved place*/,
                        const std::function<bool(std::string_view)>& write) {
  using Clock = std::chrono::steady_clock;
  if (!write(fmt::format("retry: {}\n: connected\n\n", options_.retry.count()))) return false;
  std::uint64_t sent = 0;  // the sequence number this client has, 0 = none yet
  auto next_heartbeat = Clock::now() + options_.heartbeat;
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait_until(lock, next_heartbeat, [&] { return closed_ || seq_ != sent; });
    if (closed_) return true;
    std::shared_ptr<const std::string> message;
    if (seq_ != sent) {
      message = latest_;
      sent = seq_;
    }
    lock.unlock();  // never write to a client with the hub locked
    const bool ok = write(message ? std::string_view(*message) : kHeartbeat);
    next_heartbeat = Clock::now() + options_.heartbeat;
    message.reset();
    lock.lock();
    if (!ok) return false;
  }
}

std::uint64_t EventStream::published() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return seq_;
}

}  // namespace mecanum::io
