#pragma once
// The host's protocol client for the vehicle firmware (docs/protocol.md, "Host
// side: the vehicle link"). Pure: no descriptors, no clock, no threads. The
// caller writes the bytes the command functions return to the serial port,
// hands every received byte to receive(), and passes the time (s, any
// monotonic origin) to every call, so the lockstep simulation, the real-time
// service and the tests make the same decisions.
//
// It parses every reply, matches ok / error:N to the commands in FIFO order
// (every line gets exactly one reply; the real-time '!' and '?' get none),
// mirrors the firmware's state and telemetry, and turns what the control loop
// must act on into typed, latched faults. The link is alive only while motion
// commands are acknowledged with ok.

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "control/legacy_convention.hpp"
#include "core/expected.hpp"
#include "core/twist2.hpp"
#include "io/vehicle_reply.hpp"

namespace mecanum::io {

struct VehicleLinkConfig {
  /// The thesis' firmware: SPEED:RAD:OMEGA lines (control/legacy_convention), no checksum, no
  /// replies. link_ok() then only reflects faults, silence is no fault, nothing is queued.
  bool legacy = false;
  LegacyConvention legacy_convention = LegacyConvention::vendor();
  /// s: a command unanswered for longer is lost, and the link silent (kSilent).
  double ack_timeout = 0.3;
  /// Commands awaiting their reply; one more is itself the silent fault (at 100 Hz, 64 are 0.64 s).
  std::size_t max_pending = 64;
  /// Longest reply line (the firmware's status report is about 120 characters); longer is garbage.
  std::size_t max_line = 256;
  /// More than `garbage_limit` garbage lines within `garbage_window` s is the kGarbage fault.
  int garbage_limit = 5;
  double garbage_window = 1.0;
  /// Events kept for take_events(); the oldest are dropped (and counted) beyond this.
  std::size_t max_events = 4096;
};

/// What a command waiting for ok / error:N is, as the firmware's own parser classifies it (the
/// real-time '!' and '?' wait for other answers and are not queued).
enum class CommandKind {
  kMotion,        ///< V vx vy omega, or a legacy line
  kStop,          ///< S (a motion command too: refused while the alarm is latched)
  kUnlock,        ///< $X
  kVersion,       ///< $I
  kListSettings,  ///< $$
  kSetting,       ///< $N=value
  kDefaults,      ///< $RST
};

enum class LinkFaultKind {
  kMotionRejected,   ///< error:N to a motion command (code = N)
  kAlarm,            ///< ALARM:N (code = N): motors off, latched in the firmware until $X
  kWatchdogTimeout,  ///< [MSG:link timeout, stopping]: the firmware's command watchdog fired
  kSilent,           ///< no reply within ack_timeout (or more commands waiting than max_pending)
  kReboot,           ///< [VER:...] not asked for by $I after motion was acknowledged: MCU reset
  kGarbage,          ///< more than garbage_limit garbage lines within garbage_window
  kDisconnected,     ///< the caller reported the serial port gone (report_disconnected)
};

struct LinkFault {
  LinkFaultKind kind = LinkFaultKind::kSilent;
  double t = 0.0;          ///< s, when the link noticed it
  int code = 0;            ///< kMotionRejected: error:N; kAlarm: ALARM:N; else 0
  bool requested = false;  ///< kAlarm: the host had sent the E-stop ('!') itself
  std::string detail;      ///< for people only: the command, the version, the line, the port error
};

/// A human message, e.g. "firmware rejected a motion command: error:6 (alarm latched: motion
/// refused) to 'V 100.0 0.0 0.0000*69'".
std::string describe(const LinkFault& f);
/// A stable identifier for logs and JSON: "motion_rejected", "alarm", "watchdog_timeout",
/// "silent", "reboot", "garbage", "disconnected".
std::string_view fault_name(LinkFaultKind k);

/// Why command() refused a raw line (nothing was sent, nothing queued).
struct CommandError {
  enum class Kind {
    kLegacyMode,         ///< the thesis' firmware understands nothing but motion lines
    kEmpty,              ///< nothing to send
    kBadCharacter,       ///< a byte outside printable ASCII (a newline included)
    kRealTimeCharacter,  ///< '!' or '?' act the moment they arrive: use estop / status_request
    kTooLong,            ///< longer than the firmware's line limit (with the checksum appended)
    kRefused,            ///< the firmware's parser would answer error:N (firmware_code = N)
  };
  Kind kind = Kind::kEmpty;
  int firmware_code = 0;
};
std::string describe(const CommandError& e);

enum class LinkEventKind {
  kReply,      ///< a parsed line (reply; command: the line it answered, empty if none)
  kReplyLost,  ///< a command given up on: no reply in time, garbled, or the MCU restarted
  kFault,      ///< a fault (fault), latched or not
};

struct LinkEvent {
  double t = 0.0;  ///< s, receive time (or detection time)
  LinkEventKind kind = LinkEventKind::kReply;
  std::optional<Reply> reply;               ///< kReply
  std::optional<CommandKind> command_kind;  ///< the command answered (kReply) or lost (kReplyLost)
  std::string command;                      ///< its line, for the log
  std::optional<LinkFault> fault;           ///< kFault
};

/// The newest status report and when it arrived.
struct Telemetry {
  double t = 0.0;  ///< s, receive time
  StatusReport report;
};

struct LinkCounters {
  std::uint64_t sent = 0;       ///< lines that wait for ok / error:N
  std::uint64_t acked = 0;      ///< ok matched to a command
  std::uint64_t rejected = 0;   ///< error:N matched to a command
  std::uint64_t garbage = 0;    ///< lines that are no reply (overlong ones included)
  std::uint64_t unmatched = 0;  ///< ok, error:N or $N=value with no command waiting for it
  std::uint64_t lost = 0;       ///< commands given up on (see LinkEventKind::kReplyLost)
  std::uint64_t alarms = 0;
  std::uint64_t status_reports = 0;
  std::uint64_t invalid_motion = 0;  ///< non-finite twists, sent as a stop instead
  std::uint64_t events_dropped = 0;
};

class VehicleLink {
 public:
  /// Out-of-range settings are clamped (ack_timeout >= 0.01 s, max_line >= 16, other sizes >= 1,
  /// non-finite times to the defaults); see config().
  explicit VehicleLink(const VehicleLinkConfig& cfg = {});

  // Commands: each returns the exact bytes to write (newline included) and records what it
  // waits for, so they must be sent. An empty string means this mode has nothing to send for it
  // (legacy).
  /// Body twist, vehicle frame (mm/s, rad/s), clamped to the firmware's ranges. A non-finite twist
  /// is sent as a stop (and counted): never a line the firmware would refuse.
  [[nodiscard]] std::string motion(const Twist2& body_vehicle_frame, double t);
  [[nodiscard]] std::string stop(double t);    ///< S: ramped stop (legacy: the zero-speed line)
  [[nodiscard]] std::string estop(double t);   ///< '!': expects ALARM:1 (legacy: zero-speed line)
  [[nodiscard]] std::string unlock(double t);  ///< $X
  [[nodiscard]] std::string query_version(double t);   ///< $I: [VER:...] then ok
  [[nodiscard]] std::string status_request(double t);  ///< '?': expects a status report
  /// A raw line (settings, $$, ...), checked with the firmware's own parser and sent with a
  /// checksum (one it already carries is kept).
  [[nodiscard]] Expected<std::string, CommandError> command(std::string_view line, double t);

  /// Bytes from the vehicle, in any pieces. Call it every control tick, with no bytes if none
  /// came: it also ages the commands waiting for replies.
  void receive(std::string_view bytes, double t);
  /// The caller's port is gone: kDisconnected (once per outage, however often it is called), and
  /// nothing that was waiting will be answered.
  void report_disconnected(std::string_view why, double t);

  /// True while no fault is latched, the newest answered motion command was acknowledged with ok,
  /// and nothing has been waiting for its reply (or an E-stop for its ALARM, a '?' for its report)
  /// longer than ack_timeout. False before the first motion command is acknowledged.
  /// Legacy: true while no fault is latched.
  [[nodiscard]] bool link_ok(double t) const;
  /// The first fault since the last clear_fault(); later ones go to the events only.
  [[nodiscard]] const std::optional<LinkFault>& fault() const { return fault_; }
  /// The service calls it on unlock. link_ok() then still needs a fresh ok to a motion command.
  void clear_fault();
  /// Parsed replies, lost commands and faults since the last call, oldest first.
  std::vector<LinkEvent> take_events();

  // The firmware as the link last heard it.
  [[nodiscard]] FirmwareState firmware_state() const { return state_; }
  [[nodiscard]] std::optional<double> last_reply_time() const { return last_reply_; }
  /// When the newest ok to a motion command (V, S, legacy) arrived.
  [[nodiscard]] std::optional<double> last_motion_ack_time() const { return last_motion_ack_; }
  [[nodiscard]] const std::optional<Telemetry>& telemetry() const { return telemetry_; }
  [[nodiscard]] const std::optional<std::string>& firmware_version() const { return version_; }
  /// Setting $id as last listed by $$ or acknowledged after $id=value (unknown after a reboot).
  [[nodiscard]] std::optional<double> setting(int id) const;
  [[nodiscard]] const LinkCounters& counters() const { return counters_; }
  [[nodiscard]] std::size_t pending() const { return pending_.size(); }
  [[nodiscard]] const VehicleLinkConfig& config() const { return cfg_; }

 private:
  struct Pending {
    CommandKind kind;
    std::string line;  ///< without the newline, for the log
    double sent;
    int setting = -1;  ///< kSetting: $N
    double value = 0;  ///< kSetting: the value
  };

  std::string queue(CommandKind kind, std::string line, double t, int setting = -1,
                    double value = 0);
  void age(double t);
  void handle_line(std::string_view line, double t);
  void handle_garbage(std::string_view line, double t);
  void answered(const Pending& p, Reply r, double t);
  /// Gives up on the oldest waiting command (event, counter); raises nothing.
  void lose_front(double t);
  void lose_all(double t);
  /// The kSilent fault, once per silent spell; the newest motion answer counts as failed.
  void silent(double t, std::string detail);
  void raise(LinkFault f);
  void reply_event(double t, Reply r, const Pending* answered = nullptr);
  void event(LinkEvent e);
  [[nodiscard]] bool is_motion(CommandKind k) const {
    return k == CommandKind::kMotion || k == CommandKind::kStop;
  }

  VehicleLinkConfig cfg_;
  std::deque<Pending> pending_;
  std::deque<double> estops_;  ///< send times of the '!' not yet answered by ALARM
  std::optional<double> status_sent_;
  bool motion_ok_ = false;      ///< the newest answered motion command got ok
  bool motion_seen_ = false;    ///< a motion command was acknowledged since start-up (mid-run)
  bool silent_ = false;         ///< kSilent raised and no reply since
  bool disconnected_ = false;   ///< kDisconnected raised and no byte since
  bool garbage_spell_ = false;  ///< kGarbage raised for the current burst
  std::string line_;
  bool overlong_ = false;
  std::deque<double> garbage_times_;
  std::optional<LinkFault> fault_;
  std::deque<LinkEvent> events_;
  FirmwareState state_ = FirmwareState::kUnknown;
  std::optional<double> last_reply_, last_motion_ack_;
  std::optional<Telemetry> telemetry_;
  std::optional<std::string> version_;
  std::array<std::optional<double>, 256> settings_{};
  LinkCounters counters_;
};

}  // namespace mecanum::io
