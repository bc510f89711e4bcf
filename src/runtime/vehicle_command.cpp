#include "runtime/vehicle_command.hpp"

#include "io/vehicle_commands.hpp"

namespace mecanum {

std::string velocity_command(const Twist2& body) {
  return io::velocity_line(body);
}

}  // namespace mecanum
