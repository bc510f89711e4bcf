#pragma once
// Units used everywhere in mecanum: lengths in mm, angles in rad, time in s.
// Plain doubles keep the value types small and constexpr-friendly; the names
// below document intent at API boundaries.

namespace mecanum {

using Millimetres = double;
using Radians = double;
using Seconds = double;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;

}  // namespace mecanum
