#include "io/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace mecanum::io {
namespace {

bool speed_of(int baud, speed_t& out) {
  switch (baud) {
    case 9600:
      out = B9600;
      return true;
    case 19200:
      out = B19200;
      return true;
    case 38400:
      out = B38400;
      return true;
    case 57600:
      out = B57600;
      return true;
    case 115200:
      out = B115200;
      return true;
    case 230400:
      out = B230400;
      return true;
    default:
      return false;
  }
}

}  // namespace

Result<SerialPort> SerialPort::open(const std::string& path, int baud) {
  using R = Result<SerialPort>;
  speed_t speed{};
  if (!speed_of(baud, speed))
    return R::fail(fmt::format("unsupported baud rate {} (9600 ... 230400)", baud));
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return R::fail(fmt::format("cannot open {}: {}", path, std::strerror(errno)));
  termios t{};
  if (tcgetattr(fd, &t) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    return R::fail(fmt::format("{} is not a serial port: {}", path, why));
  }
  cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS);
  cfsetispeed(&t, speed);
  cfsetospeed(&t, speed);
  if (tcsetattr(fd, TCSANOW, &t) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    return R::fail(fmt::format("cannot configure {}: {}", path, why));
  }
  return R::ok(SerialPort(fd));
}

SerialPort& SerialPort::operator=(SerialPort&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

Result<bool> SerialPort::write(const std::string& bytes, std::chrono::milliseconds timeout) {
  using R = Result<bool>;
  const auto end = std::chrono::steady_clock::now() + timeout;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR)
      return R::fail(fmt::format("write: {}", std::strerror(errno)));
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        end - std::chrono::steady_clock::now());
    if (left.count() <= 0) return R::fail("write timed out (the port does not drain)");
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, static_cast<int>(left.count()));
  }
  return R::ok(true);
}

Result<std::string> SerialPort::read_available() {
  std::string out;
  char buf[512];
  for (int guard = 0; guard < 64; ++guard) {
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n > 0) {
      out.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (n == 0) return Result<std::string>::fail("the device closed (hang-up)");
    if (errno == EAGAIN || errno == EINTR) break;
    return Result<std::string>::fail(fmt::format("read: {}", std::strerror(errno)));
  }
  return Result<std::string>::ok(std::move(out));
}

void SerialLink::drop(const std::string& why) {
  port_.reset();
  connected_ = false;
  error_ = why;
  next_try_ = std::chrono::steady_clock::now() + retry_;
}

bool SerialLink::ensure_open() {
  if (connected_) return true;
  const auto now = std::chrono::steady_clock::now();
  if (now < next_try_) return false;
  auto p = SerialPort::open(path_, baud_);
  if (!p) {
    drop(p.error());
    return false;
  }
  port_.emplace(std::move(p).take());
  connected_ = true;
  ++reconnects_;
  partial_.clear();
  return true;
}

bool SerialLink::send_line(const std::string& line) {
  return send_raw(line + "\n");
}

bool SerialLink::send_raw(const std::string& bytes) {
  if (!ensure_open()) return false;
  if (auto w = port_->write(bytes); !w) {
    drop(w.error());
    return false;
  }
  return true;
}

std::string SerialLink::read_raw() {
  if (!ensure_open()) return {};
  auto r = port_->read_available();
  if (!r) {
    drop(r.error());
    return {};
  }
  return std::move(r).take();
}

std::vector<std::string> SerialLink::poll_lines() {
  std::vector<std::string> lines;
  if (!ensure_open()) return lines;
  auto r = port_->read_available();
  if (!r) {
    drop(r.error());
    return lines;
  }
  partial_ += *r;
  for (std::size_t nl; (nl = partial_.find('\n')) != std::string::npos;) {
    std::string l = partial_.substr(0, nl);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    lines.push_back(std::move(l));
    partial_.erase(0, nl + 1);
  }
  if (partial_.size() > 4096) partial_.clear();  // a line that never ends is noise
  return lines;
}

}  // namespace mecanum::io
