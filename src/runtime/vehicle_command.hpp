#pragma once
// Host side of the firmware protocol: the motion line of the lockstep run. A
// thin forwarder to io/vehicle_commands.hpp, the one encoder the vehicle link
// uses too (built with the firmware core's checksum, so the two cannot drift).

#include <string>

#include "core/twist2.hpp"

namespace mecanum {

/// "V vx vy omega*HH" (vehicle frame, mm/s and rad/s), without the newline.
std::string velocity_command(const Twist2& body);

}  // namespace mecanum
