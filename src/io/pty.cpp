#include "io/pty.hpp"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

namespace mecanum::io {

Result<Pty> Pty::open() {
  using R = Result<Pty>;
  const int master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (master < 0) return R::fail(fmt::format("posix_openpt: {}", std::strerror(errno)));
  if (grantpt(master) != 0 || unlockpt(master) != 0) {
    ::close(master);
    return R::fail(fmt::format("grantpt/unlockpt: {}", std::strerror(errno)));
  }
  const char* name = ptsname(master);
  std::string path = name ? name : "";
  // Keep the slave open ourselves: the master then never sees a hang-up while
  // clients come and go, and we can put the line discipline in raw mode.
  const int slave = ::open(path.c_str(), O_RDWR | O_NOCTTY);
  if (slave < 0) {
    ::close(master);
    return R::fail(fmt::format("open {}: {}", path, std::strerror(errno)));
  }
  termios t{};
  tcgetattr(slave, &t);
  cfmakeraw(&t);
  cfsetispeed(&t, B57600);
  cfsetospeed(&t, B57600);
  tcsetattr(slave, TCSANOW, &t);
  return R::ok(Pty(master, slave, path));
}

Pty::Pty(Pty&& o) noexcept
    : master_(o.master_), slave_(o.slave_), path_(std::move(o.path_)), link_(std::move(o.link_)) {
  o.master_ = o.slave_ = -1;
  o.link_.clear();
}

Pty::~Pty() {
  if (!link_.empty()) ::unlink(link_.c_str());
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
}

Result<bool> Pty::link(const std::string& link) {
  ::unlink(link.c_str());
  if (::symlink(path_.c_str(), link.c_str()) != 0)
    return Result<bool>::fail(
        fmt::format("cannot create symlink {} -> {}: {}", link, path_, std::strerror(errno)));
  link_ = link;
  return Result<bool>::ok(true);
}

std::string Pty::read() {
  std::string out;
  char buf[256];
  for (int guard = 0; guard < 64; ++guard) {  // bounded: at most 16 KiB per call
    const ssize_t n = ::read(master_, buf, sizeof buf);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  return out;
}

void Pty::write(const std::string& bytes) {
  std::size_t done = 0;
  for (int guard = 0; done < bytes.size() && guard < 64; ++guard) {
    const ssize_t n = ::write(master_, bytes.data() + done, bytes.size() - done);
    if (n <= 0) break;  // EAGAIN: nobody reads; a real serial port would drop too
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace mecanum::io
