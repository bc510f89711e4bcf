#pragma once
// Mecanum kinematics of a four-wheel vehicle with 45-degree rollers in the
// usual "X" arrangement (rollers of the four wheels form an X seen from above).
//
// Portable core: C++14, no STL, no heap, no AVR headers. The same template is
// compiled for the ATmega328P (Real = float) and into the host (Real = double),
// so firmware, simulator and host planner cannot disagree about the geometry.
//
// Frame: vehicle x forward, y left, omega counter-clockwise (REP 103).
// Geometric wheel surface speeds (mm/s, > 0 drives the vehicle forward):
//   front-left  = vx - vy - L*omega
//   front-right = vx + vy + L*omega
//   rear-left   = vx + vy - L*omega
//   rear-right  = vx - vy + L*omega
// with L = half_base + half_span (eq. 3-1 of the thesis, in REP 103 axes).
// Output channels (motor 1..4 on the board) map onto geometric wheels through
// `channel_wheel` and a sign per channel (the Nexus kit mirrors its right side).

#include <math.h>
#include <stdint.h>

namespace mecanum_fw {

enum WheelPosition : uint8_t { kFrontLeft = 0, kFrontRight = 1, kRearLeft = 2, kRearRight = 3 };

static const uint8_t kWheelCount = 4;

template <typename Real>
struct MecanumGeometry {
  Real half_base;                      ///< mm, half the distance between front and rear axle (la)
  Real half_span;                      ///< mm, half the distance between left and right wheels (lb)
  Real wheel_limit;                    ///< mm/s, largest surface speed a wheel may be asked for
  uint8_t channel_wheel[kWheelCount];  ///< channel i drives this geometric wheel
  int8_t channel_sign[kWheelCount];    ///< +1, or -1 where a channel is mirrored
};

/// Row of the inverse Jacobian for a geometric wheel: speed = a*vx + b*vy + c*L*omega.
inline void mecanum_row(uint8_t wheel, int8_t& a, int8_t& b, int8_t& c) {
  a = 1;
  b = (wheel == kFrontLeft || wheel == kRearRight) ? -1 : 1;
  c = (wheel == kFrontLeft || wheel == kRearLeft) ? -1 : 1;
}

/// Inverse kinematics: body twist -> channel surface speeds (mm/s, channel signs applied).
template <typename Real>
void mecanum_inverse(const MecanumGeometry<Real>& g, Real vx, Real vy, Real omega,
                     Real out[kWheelCount]) {
  const Real l = g.half_base + g.half_span;
  for (uint8_t i = 0; i < kWheelCount; ++i) {
    int8_t a, b, c;
    mecanum_row(g.channel_wheel[i], a, b, c);
    out[i] = static_cast<Real>(g.channel_sign[i]) * (a * vx + b * vy + c * l * omega);
  }
}

/// The control tick's inverse kinematics in fixed point, adds only: vx, vy and
/// l_omega = L * omega in one integer unit (the firmware's Q8 encoder counts per
/// tick) -> channel setpoints in that unit, channel signs applied. Exact integer
/// arithmetic: it equals mecanum_inverse of the same (already quantised) twist,
/// so the only difference to the real-valued kinematics is the rounding of the
/// three inputs (at most 3 x 0.5 units per channel).
inline void mecanum_inverse_fixed(const uint8_t channel_wheel[kWheelCount],
                                  const int8_t channel_sign[kWheelCount], int32_t vx, int32_t vy,
                                  int32_t l_omega, int32_t out[kWheelCount]) {
  // The row signs are fixed per channel: no multiply (an int32 multiply by +-1
  // costs ~40 cycles on the AVR).
  const int32_t plus = vx + vy, minus = vx - vy;
  for (uint8_t i = 0; i < kWheelCount; ++i) {
    const uint8_t wheel = channel_wheel[i];
    const bool cross = wheel == kFrontLeft || wheel == kRearRight;  // vx - vy
    const bool left = wheel == kFrontLeft || wheel == kRearLeft;    // - L w
    int32_t sp = (cross ? minus : plus) + (left ? -l_omega : l_omega);
    out[i] = channel_sign[i] < 0 ? -sp : sp;
  }
}

/// Forward kinematics: channel surface speeds -> body twist. This is the exact
/// least-squares solution (J^T J is diagonal for the mecanum Jacobian, so the
/// pseudo-inverse is J^T scaled per column); a wheel set that no rigid motion
/// explains (slip) gives the twist with the smallest squared wheel residual.
template <typename Real>
void mecanum_forward(const MecanumGeometry<Real>& g, const Real in[kWheelCount], Real& vx, Real& vy,
                     Real& omega) {
  const Real l = g.half_base + g.half_span;
  Real sx = 0, sy = 0, sw = 0;
  for (uint8_t i = 0; i < kWheelCount; ++i) {
    int8_t a, b, c;
    mecanum_row(g.channel_wheel[i], a, b, c);
    const Real w = static_cast<Real>(g.channel_sign[i]) * in[i];
    sx += a * w;
    sy += b * w;
    sw += c * w;
  }
  vx = sx / 4;
  vy = sy / 4;
  omega = sw / (4 * l);
}

// Largest |wheel| over the four rows: |vx| + max(|vy + L w|, |vy - L w|), and
// max(|p + q|, |p - q|) = |p| + |q|: the translation's part and the rotation's.
template <typename Real>
Real mecanum_translation_peak(Real vx, Real vy) {
  return fabs(vx) + fabs(vy);
}
template <typename Real>
Real mecanum_rotation_peak(const MecanumGeometry<Real>& g, Real omega) {
  return (g.half_base + g.half_span) * fabs(omega);
}

/// Factor in (0, 1] by which the whole twist must be scaled so that no wheel
/// exceeds wheel_limit. Scaling all three components by one factor keeps the
/// direction of travel and the ratio of turning to translation. A NaN twist gives 0.
template <typename Real>
Real mecanum_saturation_scale(const MecanumGeometry<Real>& g, Real vx, Real vy, Real omega) {
  const Real peak = mecanum_translation_peak(vx, vy) + mecanum_rotation_peak(g, omega);
  if (peak != peak) return 0;  // NaN in the command: stop rather than drive garbage
  if (!(peak > g.wheel_limit)) return 1;
  return g.wheel_limit / peak;
}

/// Factor in [0, 1] for the rotation alone that brings every wheel within
/// wheel_limit with the translation kept: 0 when the translation alone needs
/// all of it or more, or for NaN input.
template <typename Real>
Real mecanum_rotation_headroom_scale(const MecanumGeometry<Real>& g, Real vx, Real vy, Real omega) {
  const Real translation = mecanum_translation_peak(vx, vy);
  const Real rotation = mecanum_rotation_peak(g, omega);
  if (translation != translation || rotation != rotation) return 0;
  if (!(translation + rotation > g.wheel_limit)) return 1;
  if (!(translation < g.wheel_limit)) return 0;
  return (g.wheel_limit - translation) / rotation;
}

}  // namespace mecanum_fw
