#pragma once
// Host side of the firmware protocol: command lines built with the firmware's
// own checksum function (firmware/core/protocol.h), so the two cannot drift.

#include <string>

#include "core/twist2.hpp"

namespace mecanum {

/// "V vx vy omega*HH" (vehicle frame, mm/s and rad/s), without the newline.
std::string velocity_command(const Twist2& body);

}  // namespace mecanum
