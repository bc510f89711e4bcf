#pragma once
// Identification of the plant the drive loop acts on, from a session's log.csv
// (docs/report-format.md): the command the service sent every tick, the
// firmware's status reports (its ramped twist, the measured wheel speeds, its
// odometry) and the raw tracker poses.
//
// The model (docs/control.md "The plant"):
//
//   command --radio d_down--> firmware ramp (accel) --> wheel lag (tau) --> body
//   body --slip (forward / sideways efficiency)--> tracker --latency--> service
//   firmware report --radio d_up--> service
//
// Only sums of delays are observable from the host: the ramped twist in a report
// is the command delayed by the round trip d_down + d_up; the tracker shows the
// body delayed by d_down + tracker latency. The radio's share of the round
// trip (less the lines' transfer and the firmware's tick) is assumed the same
// both ways. Every estimate is a bounded grid
// search over a least-squares cost (the cost is a few hundred thousand
// operations per grid point at most: logs are capped).

#include <array>
#include <cstddef>
#include <istream>
#include <optional>
#include <string>
#include <vector>

#include "core/pose2.hpp"
#include "core/result.hpp"
#include "core/twist2.hpp"
#include "kinematics/mecanum.hpp"

namespace mecanum {

/// The columns identification needs, one entry per logged tick.
struct PlantLog {
  struct Report {  ///< one distinct firmware status report
    double t = 0;  ///< s, when the service received it
    Twist2 ramped;
    std::array<double, 4> wheel_speed{};
    Pose2 odometry;
  };
  std::vector<double> t;
  std::vector<Twist2> command;                ///< vehicle frame
  std::vector<std::optional<Pose2>> tracker;  ///< the raw tracker pose, if one came this tick
  std::vector<Report> reports;                ///< distinct reports, in order of arrival
};

/// Hard limits on what is read (bounded cost): rows and bytes per line.
inline constexpr std::size_t kMaxPlantLogRows = (1u << 21) + 1;
inline constexpr std::size_t kMaxPlantLogLine = 4096;

/// Parses a log.csv. Fails with a clear message on a missing column, a row
/// with the wrong number of fields, a non-numeric or non-finite value in a
/// used column (empty is allowed only where the log leaves it empty: tracker
/// and telemetry), time going backwards, or a log beyond the limits above.
Result<PlantLog> parse_plant_log(std::istream& in);

/// What identification assumes of the firmware's wheel speed loop (its
/// defaults, firmware/core/settings.cpp): a PI without feed-forward every tick
/// on the counts of the last tick, driving motors of `gain` mm/s per PWM step.
struct WheelSpeedLoop {
  double kp = 0.1363;         ///< $5, PWM per mm/s
  double ki = 6.82;           ///< $6, PWM per mm
  double gain = 628.3 / 255;  ///< mm/s per PWM step at steady state (120 rpm, 100 mm wheels)
  double tick = 0.010;        ///< s
};

/// The part of the round trip that is not the radio: the lines' transfer at
/// 57600 baud (a motion command ~3.5 ms, a status report ~16 ms) and the wait
/// for the firmware's 10 ms tick on either end. Measured in the simulated lab
/// with the radio's latency set to 0 (tests/test_plant_identification.cpp).
struct LinkTiming {
  double overhead = 0.030;  ///< s
};

struct PlantModel {
  double round_trip = 0;  ///< s, radio there and back (command -> report of its effect)
  double radio_latency =
      0;  ///< s, one way: (round_trip - LinkTiming::overhead) / 2, symmetric assumed
  double ramp_accel = 0;      ///< mm/s^2, the firmware's translation ramp
  bool ramp_reached = false;  ///< false: the command never asked more; ramp_accel is a lower bound
  double wheel_lag = 0;  ///< s, first-order lag of the measured wheel speed behind the ramped twist
  double motor_tau = 0;  ///< s, the motors' own lag inside the firmware's speed loop
  double command_to_tracker = 0;   ///< s, command -> the tracker shows its effect (minus the lag)
  double tracker_latency = 0;      ///< s, command_to_tracker - radio_latency
  double forward_efficiency = 1;   ///< tracker / odometry distance, forward
  double sideways_efficiency = 1;  ///< tracker / odometry distance, sideways
  double rotation_efficiency = 1;  ///< tracker / odometry rotation
  /// RMS residuals of the fits (mm/s) and how much data each used.
  double ramp_rms = 0, wheel_rms = 0, tracker_rms = 0;
  std::size_t reports = 0, tracker_samples = 0;
  double moving_s = 0;  ///< s of the log with a non-zero command
};

/// Identifies the plant; fails when the log has too little motion to tell
/// (at least 2 s of commanded motion, 20 status reports, 50 tracker poses).
Result<PlantModel> identify_plant(const PlantLog& log, const MecanumConfig& kinematics,
                                  const WheelSpeedLoop& loop = {}, const LinkTiming& link = {});

/// The model's prediction along the log, for plots: at every report, the
/// ramped twist and the body twist the wheels make (vx, vy; vehicle frame).
struct PlantPrediction {
  std::vector<double> t;
  std::vector<Twist2> ramped, wheels;  ///< model
  std::vector<Twist2> ramped_measured, wheels_measured;
};
PlantPrediction predict_plant(const PlantLog& log, const MecanumConfig& kinematics,
                              const PlantModel& model, const WheelSpeedLoop& loop = {});

}  // namespace mecanum
