#pragma once
// Serial port on Linux termios (/dev/rfcomm0 for the HC-05, /dev/ttyUSB0, a
// pty): raw 8N1 at a chosen baud rate, non-blocking, every wait bounded.
// SerialLink adds line assembly and reconnects when the port goes away
// (Bluetooth drops, USB unplugged).

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"

namespace mecanum::io {

class SerialPort {
 public:
  /// Opens `path` raw 8N1 at `baud` (9600 ... 230400).
  static Result<SerialPort> open(const std::string& path, int baud);
  SerialPort(SerialPort&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  SerialPort& operator=(SerialPort&& o) noexcept;
  SerialPort(const SerialPort&) = delete;
  ~SerialPort();

  /// Writes everything within `timeout` or fails (the port is then unusable).
  Result<bool> write(const std::string& bytes,
                     std::chrono::milliseconds timeout = std::chrono::milliseconds(100));
  /// What has arrived, without waiting; fails when the device went away.
  Result<std::string> read_available();

 private:
  explicit SerialPort(int fd) : fd_(fd) {}
  int fd_ = -1;
};

/// Line-oriented, reconnecting link to the vehicle.
class SerialLink {
 public:
  SerialLink(std::string path, int baud) : path_(std::move(path)), baud_(baud) {}
  /// Opens the port if it is not open (at most every `retry` after a failure).
  bool ensure_open();
  /// Sends one line (a '\n' is appended); false if the port is not usable.
  bool send_line(const std::string& line);
  /// Complete lines received since the last call (without "\r\n").
  std::vector<std::string> poll_lines();
  /// Sends bytes as they are (real-time characters such as '!' have no newline).
  bool send_raw(const std::string& bytes);
  /// Raw bytes received since the last call (for a caller that assembles lines itself).
  std::string read_raw();
  [[nodiscard]] bool connected() const { return connected_; }
  [[nodiscard]] const std::string& last_error() const { return error_; }
  [[nodiscard]] int reconnects() const { return reconnects_; }

 private:
  void drop(const std::string& why);

  std::string path_;
  int baud_;
  std::optional<SerialPort> port_;
  bool connected_ = false;
  int reconnects_ = -1;  ///< the first open is not a reconnect
  std::string partial_, error_;
  std::chrono::steady_clock::time_point next_try_{};
  std::chrono::milliseconds retry_{200};
};

}  // namespace mecanum::io
