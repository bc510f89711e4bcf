#include "io/http_connection.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace mecanum::io::detail {

namespace {

// Chunked request bodies carry size lines and CRLFs besides the data.
constexpr std::size_t kChunkFramingAllowance = 16 * 1024;
// Lingering close: how long and how much to discard before closing anyway.
constexpr auto kLingerTime = std::chrono::milliseconds(200);
constexpr std::size_t kLingerBytes = 256 * 1024;

void address_of(const sockaddr_storage& a, std::string& ip, int& port) {
  char text[INET6_ADDRSTRLEN] = {};
  if (a.ss_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
    inet_ntop(AF_INET, &v4->sin_addr, text, sizeof text);
    port = ntohs(v4->sin_port);
  } else if (a.ss_family == AF_INET6) {
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
    inet_ntop(AF_INET6, &v6->sin6_addr, text, sizeof text);
    port = ntohs(v6->sin6_port);
  }
  ip = text;
}

const char* reason(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 408:
      return "Request Timeout";
    case 413:
      return "Payload Too Large";
    case 431:
      return "Request Header Fields Too Large";
    case 503:
      return "Service Unavailable";
    default:
      return "Error";
  }
}

}  // namespace

Connection::Connection(socket_t fd, int wake_fd, const ConnectionLimits& limits)
    : fd_(fd), wake_fd_(wake_fd), limits_(limits), deadline_(Clock::now() + limits.read_timeout) {}

Connection::Wait Connection::wait(short events, Clock::time_point deadline) const {
  for (;;) {
    pollfd fds[2] = {{fd_, events, 0}, {wake_fd_, POLLIN, 0}};
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
    const int ms = static_cast<int>(std::clamp<long long>(left.count(), 0, 60'000));
    const int n = ::poll(fds, wake_fd_ >= 0 ? 2 : 1, ms);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Wait::error;
    if (wake_fd_ >= 0 && (fds[1].revents & POLLIN)) return Wait::stopped;
    if (n == 0) {
      if (Clock::now() >= deadline) return Wait::timeout;
      continue;  // the 60 s clamp ended the poll, not the deadline
    }
    if (fds[0].revents & (events | POLLHUP)) return Wait::ready;  // a read then sees the end
    return Wait::error;                                           // POLLERR, POLLNVAL
  }
}

bool Connection::is_readable() const {
  return begin_ < end_ || wait(POLLIN, deadline_) == Wait::ready;
}

bool Connection::is_writable() const {
  return wait(POLLOUT, Clock::now() + limits_.write_timeout) == Wait::ready;
}

bool Connection::wait_for_request(std::chrono::milliseconds idle) {
  if (begin_ < end_) return true;
  return wait(POLLIN, Clock::now() + idle) == Wait::ready;
}

void Connection::begin_request() {
  deadline_ = Clock::now() + limits_.read_timeout;
  in_headers_ = true;
  line_length_ = 0;
  line_starts_with_cr_ = false;
  header_bytes_ = body_bytes_ = written_ = 0;
  failure_ = Failure::none;
  close_ = false;
}

bool Connection::account(const char* data, std::size_t n) {
  std::size_t i = 0;
  for (; i < n && in_headers_; ++i) {
    if (++header_bytes_ > limits_.max_header_bytes) {
      failure_ = Failure::header_too_large;
      return false;
    }
    // cpp-httplib ends the headers at the first line that is exactly CRLF.
    const char c = data[i];
    if (c == '\n') {
      if (line_length_ == 1 && line_starts_with_cr_) in_headers_ = false;
      line_length_ = 0;
    } else {
      if (line_length_ == 0) line_starts_with_cr_ = c == '\r';
      ++line_length_;
    }
  }
  body_bytes_ += n - i;
  if (body_bytes_ > limits_.max_body_bytes + kChunkFramingAllowance) {
    failure_ = Failure::body_too_large;
    return false;
  }
  return true;
}

ssize_t Connection::read(char* ptr, size_t size) {
  if (failure_ != Failure::none) return -1;
  if (begin_ == end_) {
    for (;;) {
      const Wait w = wait(POLLIN, deadline_);
      if (w == Wait::timeout) failure_ = Failure::timeout;
      if (w == Wait::stopped) failure_ = Failure::stopped;
      if (w != Wait::ready) return -1;
      const ssize_t n = ::recv(fd_, buffer_, sizeof buffer_, MSG_DONTWAIT);
      if (n == 0) return 0;  // the peer closed
      if (n > 0) {
        begin_ = 0;
        end_ = static_cast<std::size_t>(n);
        break;
      }
      if (errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK) return -1;
    }
  }
  const std::size_t n = std::min(size, end_ - begin_);
  if (!account(buffer_ + begin_, n)) return -1;
  std::memcpy(ptr, buffer_ + begin_, n);
  begin_ += n;
  return static_cast<ssize_t>(n);
}

ssize_t Connection::write(const char* ptr, size_t size) {
  const auto deadline = Clock::now() + limits_.write_timeout;
  for (;;) {
    const ssize_t n = ::send(fd_, ptr, size, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n >= 0) {
      written_ += static_cast<std::size_t>(n);
      return n;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return -1;
    // The peer's window is full: wait for progress, not longer than the write timeout.
    if (wait(POLLOUT, deadline) != Wait::ready) return -1;
  }
}

void Connection::get_remote_ip_and_port(std::string& ip, int& port) const {
  sockaddr_storage a{};
  socklen_t len = sizeof a;
  if (::getpeername(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0) address_of(a, ip, port);
}

void Connection::get_local_ip_and_port(std::string& ip, int& port) const {
  sockaddr_storage a{};
  socklen_t len = sizeof a;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0) address_of(a, ip, port);
}

void Connection::write_raw_response(int status, const std::string& json_body) {
  const std::string text = fmt::format(
      "HTTP/1.1 {} {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n"
      "Connection: close\r\n\r\n{}",
      status, reason(status), json_body.size(), json_body);
  // Small enough for an empty socket buffer; never waits for the peer.
  const ssize_t n = ::send(fd_, text.data(), text.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  if (n > 0) written_ += static_cast<std::size_t>(n);
}

void Connection::close_lingering() {
  ::shutdown(fd_, SHUT_WR);
  const auto until = Clock::now() + kLingerTime;
  std::size_t discarded = 0;
  char sink[4096];
  while (discarded < kLingerBytes && wait(POLLIN, until) == Wait::ready) {
    const ssize_t n = ::recv(fd_, sink, sizeof sink, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN)) break;
    if (n > 0) discarded += static_cast<std::size_t>(n);
  }
  ::close(fd_);
}

void Connection::close_now() {
  ::shutdown(fd_, SHUT_RDWR);
  ::close(fd_);
}

}  // namespace mecanum::io::detail
