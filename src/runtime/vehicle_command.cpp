#include "runtime/vehicle_command.hpp"

#include <fmt/format.h>

#include "protocol.h"

namespace mecanum {

std::string velocity_command(const Twist2& body) {
  // Values within the firmware's accepted ranges and digit counts.
  auto clamp = [](double v, double lim) { return v > lim ? lim : (v < -lim ? -lim : v); };
  const std::string line = fmt::format("V {:.1f} {:.1f} {:.4f}", clamp(body.vx, 5000),
                                       clamp(body.vy, 5000), clamp(body.omega, 100));
  return fmt::format("{}*{:02X}", line,
                     mecanum_fw::line_checksum(line.data(), static_cast<uint8_t>(line.size())));
}

}  // namespace mecanum
