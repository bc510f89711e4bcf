#pragma once
// A private mosquitto for tests: a free loopback port, a config of its own
// (listener on 127.0.0.1 only, no persistence, anonymous clients), started as
// a child process; ready when its log says it opened the listener (a
// readiness signal read from its output, no sleeps); killed at the end, and its
// directory removed (a suite run starts hundreds).

#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace mecanum::testing {

/// A port the kernel just handed out on 127.0.0.1 (free unless raced).
inline int free_loopback_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

class MosquittoBroker {
 public:
  /// Starts the broker; `error()` says why not (then port() is 0).
  MosquittoBroker() {
    for (int attempt = 0; attempt < 3 && !ready_; ++attempt) launch();
  }
  ~MosquittoBroker() { kill_now(); }
  MosquittoBroker(const MosquittoBroker&) = delete;
  MosquittoBroker& operator=(const MosquittoBroker&) = delete;

  [[nodiscard]] int port() const { return ready_ ? port_ : 0; }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] const std::string& log() const { return log_; }

 private:
  void launch() {
    char dir_template[] = "/tmp/mecanum-mosquitto-XXXXXX";
    const char* dir = mkdtemp(dir_template);
    if (!dir) {
      error_ = "mkdtemp failed";
      return;
    }
    port_ = free_loopback_port();
    dir_ = dir;
    conf_ = dir_ + "/mosquitto.conf";
    std::ofstream(conf_) << "listener " << port_ << " 127.0.0.1\n"
                         << "allow_anonymous true\npersistence false\nset_tcp_nodelay true\n"
                         << "log_dest stderr\nlog_type error\nlog_type warning\nlog_type notice\n"
                         << "log_type information\nlog_timestamp false\n";
    int out[2];
    if (pipe(out) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      dup2(out[1], STDERR_FILENO);
      close(out[0]);
      execl(MOSQUITTO_BIN, MOSQUITTO_BIN, "-c", conf_.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    close(out[1]);
    fd_ = out[0];
    fcntl(fd_, F_SETFL, O_NONBLOCK);
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, 100) > 0) {
        char buf[512];
        const ssize_t n = read(fd_, buf, sizeof buf);
        if (n == 0) break;  // exited
        if (n > 0) log_.append(buf, static_cast<std::size_t>(n));
      }
      if (log_.find("Opening ipv4 listen socket on port " + std::to_string(port_)) !=
              std::string::npos &&
          log_.find("running") != std::string::npos) {
        ready_ = true;
        return;
      }
      if (log_.find("Error") != std::string::npos) break;
    }
    error_ = "mosquitto did not start: " + log_;
    kill_now();
  }
  void kill_now() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
    if (fd_ >= 0) close(fd_);
    fd_ = -1;
    if (!dir_.empty()) {
      std::remove(conf_.c_str());
      rmdir(dir_.c_str());
      dir_.clear();
    }
  }
  int port_ = 0;
  pid_t pid_ = -1;
  int fd_ = -1;
  bool ready_ = false;
  std::string dir_, conf_, error_, log_;
};

}  // namespace mecanum::testing
