#pragma once
// A pseudo-terminal pair in raw mode: the simulator keeps the master, a client
// (mecanum run, the thesis' host script, a serial terminal) opens the slave
// path like any serial port.

#include <string>

#include "core/result.hpp"

namespace mecanum::io {

class Pty {
 public:
  static Result<Pty> open();
  Pty(Pty&& o) noexcept;
  Pty& operator=(Pty&&) = delete;
  Pty(const Pty&) = delete;
  ~Pty();

  /// The slave device, e.g. /dev/pts/3.
  [[nodiscard]] const std::string& path() const { return path_; }
  /// Creates (replacing) a symlink at `link` to the slave; removed again by the destructor.
  Result<bool> link(const std::string& link);
  /// Non-blocking read from the master: bytes the client wrote (empty if none).
  std::string read();
  /// Writes to the master (the client reads it); drops bytes when nobody reads and the buffer is
  /// full.
  void write(const std::string& bytes);

 private:
  Pty(int master, int slave, std::string path)
      : master_(master), slave_(slave), path_(std::move(path)) {}
  int master_ = -1, slave_ = -1;
  std::string path_, link_;
};

}  // namespace mecanum::io
