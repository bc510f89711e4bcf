#pragma once
// One accepted HTTP connection as a cpp-httplib Stream, with the bounds the
// library itself does not enforce (internal to io/http_server):
//
// - a deadline for the whole request (request line, headers, body) counted
//   from its first byte: cpp-httplib's read timeout applies per read call, so a
//   client trickling a byte a second ("slowloris") would hold a worker forever;
// - a cap on the header bytes and on the body bytes of a request: cpp-httplib
//   grows a line until its end before checking its length, accepts any number
//   of header lines, and reads chunked or unsized bodies without a limit;
// - a progress timeout for every write, so a client that stops reading cannot
//   hold a worker;
// - a wake descriptor: once it is readable (the server stops) every wait here
//   ends at once, so stop() does not wait for idle or half-sent connections.
//
// Reads are buffered (cpp-httplib reads headers one byte at a time) and the
// buffer lives as long as the connection, so pipelined requests are kept.

#include <httplib.h>

#include <chrono>
#include <cstddef>
#include <string>

namespace mecanum::io::detail {

struct ConnectionLimits {
  std::chrono::milliseconds read_timeout{5000};
  std::chrono::milliseconds write_timeout{5000};
  std::size_t max_header_bytes = 16 * 1024;
  std::size_t max_body_bytes = 64 * 1024;
};

class Connection final : public httplib::Stream {
 public:
  /// Why the current request could not be read.
  enum class Failure { none, timeout, header_too_large, body_too_large, stopped };

  Connection(socket_t fd, int wake_fd, const ConnectionLimits& limits);

  bool is_readable() const override;
  bool is_writable() const override;
  ssize_t read(char* ptr, size_t size) override;
  ssize_t write(const char* ptr, size_t size) override;
  void get_remote_ip_and_port(std::string& ip, int& port) const override;
  void get_local_ip_and_port(std::string& ip, int& port) const override;
  socket_t socket() const override { return fd_; }

  /// Waits up to `idle` for the next request's first byte (true), or the peer
  /// closing (true: the next read sees the end), or not (false: timeout, stop).
  bool wait_for_request(std::chrono::milliseconds idle);
  /// Starts a request: its deadline and byte counts.
  void begin_request();
  [[nodiscard]] Failure failure() const { return failure_; }
  [[nodiscard]] std::size_t written() const { return written_; }  ///< this request
  /// The request's body was not read (it was refused early): close afterwards.
  void close_after_response() { close_ = true; }
  [[nodiscard]] bool must_close() const { return close_ || failure_ != Failure::none; }
  /// Writes a complete response without waiting for the peer (best effort),
  /// for answers given outside cpp-httplib (busy, timeout, header too large).
  void write_raw_response(int status, const std::string& json_body);
  /// Half-closes, reads and discards what the peer still sends for a bounded
  /// time (so an early answer is not lost to a reset), then closes.
  void close_lingering();
  void close_now();

 private:
  enum class Wait { ready, timeout, stopped, error };
  using Clock = std::chrono::steady_clock;
  Wait wait(short events, Clock::time_point deadline) const;
  bool account(const char* data, std::size_t n);  // false: a cap is exceeded

  socket_t fd_;
  int wake_fd_;
  ConnectionLimits limits_;
  char buffer_[8192];
  std::size_t begin_ = 0, end_ = 0;  // unread bytes: buffer_[begin_, end_)
  Clock::time_point deadline_;
  bool in_headers_ = true;
  std::size_t line_length_ = 0;  // bytes of the current header line so far
  bool line_starts_with_cr_ = false;
  std::size_t header_bytes_ = 0, body_bytes_ = 0, written_ = 0;
  Failure failure_ = Failure::none;
  bool close_ = false;
};

}  // namespace mecanum::io::detail
