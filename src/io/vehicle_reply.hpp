#pragma once
// One line from the vehicle's firmware, parsed (docs/protocol.md, "Replies" and
// "Status report"): pure, no I/O, strict. Anything that is not exactly one of
// the firmware's reply forms is garbage: a radio bit flip must never turn into
// a number in the state.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/pose2.hpp"
#include "core/twist2.hpp"

namespace mecanum::io {

/// The firmware's state as it reports it (firmware/core/vehicle_core.h); kUnknown until heard.
enum class FirmwareState { kUnknown, kIdle, kRun, kTimeout, kAlarm };

/// One sonar's newest reading from `|U:d|UA:a` (firmware 0.3.0, docs/protocol.md).
struct SonarReading {
  enum class Kind {
    kRange,   ///< an echo at range_mm
    kNoEcho,  ///< nothing within the sensor's range (d = 0)
    kDead,    ///< the sensor does not answer (d = -1); skipped by the firmware, re-probed
  };
  Kind kind = Kind::kDead;
  double range_mm = 0.0;  ///< kRange only
  /// s since the reading was taken (at its ping), as the firmware counts it; for kDead since
  /// the last good reading. Saturates at 65.535 s (then also "never").
  double age_s = 65.535;
};

/// `<State|V:..|W:..|C:..|O:..>`: what the firmware executes and measures.
struct StatusReport {
  FirmwareState state = FirmwareState::kUnknown;
  Twist2 ramped;                         ///< V: ramped body twist (vehicle frame), mm/s, rad/s
  std::array<double, 4> wheel_speed{};   ///< W: measured wheel surface speed per channel, mm/s
  std::array<std::int64_t, 4> counts{};  ///< C: cumulative encoder counts per channel
  Pose2 odometry;                        ///< O: x, y (mm), phi (rad) since power-up
  /// U: and UA: (firmware 0.3.0): sonar i = bus address 0x11 + i. Both fields or neither.
  std::array<SonarReading, 4> sonar{};
  bool has_sonar = false;  ///< false when the report has no |U: (a 0.2.0 firmware)
  /// Fields this host does not know (`|R:wdt`), kept verbatim for the log, in order.
  std::vector<std::pair<std::string, std::string>> extra;
};

enum class ReplyKind {
  kOk,       ///< `ok`: the oldest unanswered line was executed
  kError,    ///< `error:N`: the oldest unanswered line was rejected (code)
  kAlarm,    ///< `ALARM:N` (code); sent at once, answers no line
  kMessage,  ///< `[MSG:text]` (text)
  kVersion,  ///< `[VER:text]` (text): the answer to $I, or the start-up banner
  kStatus,   ///< a status report (status)
  kSetting,  ///< `$N=value` (setting, value), a line of the $$ listing
  kGarbage,  ///< anything else (text: the line, made printable)
};

struct Reply {
  ReplyKind kind = ReplyKind::kGarbage;
  int code = 0;        ///< error:N, ALARM:N
  int setting = -1;    ///< $N
  double value = 0.0;  ///< $N=value
  std::string text;    ///< message, version, or the garbage line (non-printables as \xNN)
  StatusReport status;
};

/// Parses one line without its terminator. Empty lines are not replies; they are garbage here
/// (the line assembler skips them before calling this).
Reply parse_reply(std::string_view line);

/// The meaning of `error:N` as docs/protocol.md states it, e.g. 6 -> "alarm latched: motion
/// refused"; "unknown error code" for codes the firmware does not define.
std::string_view error_meaning(int code);

/// "Idle", "Run", "Timeout", "Alarm", "unknown".
std::string_view state_name(FirmwareState s);

/// The line with every byte outside printable ASCII written as \xNN, cut to `max` characters
/// (with "..." appended when cut): safe to log and to show.
std::string printable(std::string_view line, std::size_t max = 80);

}  // namespace mecanum::io
