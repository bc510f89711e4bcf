#include "io/vehicle_link.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "io/vehicle_commands.hpp"
#include "protocol.h"

namespace mecanum::io {
namespace {

bool finite(const Twist2& v) {
  return std::isfinite(v.vx) && std::isfinite(v.vy) && std::isfinite(v.omega);
}

std::string_view alarm_meaning(int code) {
  return code == 1 ? "E-stop received" : "unknown alarm";
}

VehicleLinkConfig sane(VehicleLinkConfig c) {
  const VehicleLinkConfig d;
  if (!std::isfinite(c.ack_timeout)) c.ack_timeout = d.ack_timeout;
  c.ack_timeout = std::max(c.ack_timeout, 0.01);
  if (!std::isfinite(c.garbage_window) || c.garbage_window < 0) c.garbage_window = d.garbage_window;
  c.garbage_limit = std::max(c.garbage_limit, 0);
  c.max_pending = std::max<std::size_t>(c.max_pending, 1);
  c.max_line = std::max<std::size_t>(c.max_line, 16);
  c.max_events = std::max<std::size_t>(c.max_events, 1);
  return c;
}

}  // namespace

std::string_view fault_name(LinkFaultKind k) {
  switch (k) {
    case LinkFaultKind::kMotionRejected:
      return "motion_rejected";
    case LinkFaultKind::kAlarm:
      return "alarm";
    case LinkFaultKind::kWatchdogTimeout:
      return "watchdog_timeout";
    case LinkFaultKind::kSilent:
      return "silent";
    case LinkFaultKind::kReboot:
      return "reboot";
    case LinkFaultKind::kGarbage:
      return "garbage";
    case LinkFaultKind::kDisconnected:
      return "disconnected";
  }
  return "unknown";
}

std::string describe(const LinkFault& f) {
  switch (f.kind) {
    case LinkFaultKind::kMotionRejected:
      return fmt::format("firmware rejected a motion command: error:{} ({}) to '{}'", f.code,
                         error_meaning(f.code), f.detail);
    case LinkFaultKind::kAlarm:
      return fmt::format("firmware alarm ALARM:{} ({}){}: motors off, latched until $X", f.code,
                         alarm_meaning(f.code),
                         f.requested ? ", the E-stop the host sent"
                                     : ", not sent by the host (radio noise or another sender)");
    case LinkFaultKind::kWatchdogTimeout:
      return fmt::format(
          "the firmware's watchdog stopped the vehicle: no motion command reached it within its "
          "timeout ($10) ({})",
          f.detail);
    case LinkFaultKind::kSilent:
      return fmt::format("the vehicle link is silent: {}", f.detail);
    case LinkFaultKind::kReboot:
      return fmt::format(
          "the firmware restarted mid-run ([VER:{}] not asked for): the vehicle is at rest with "
          "the "
          "settings from its EEPROM",
          f.detail);
    case LinkFaultKind::kGarbage:
      return fmt::format("garbage from the vehicle: {}", f.detail);
    case LinkFaultKind::kDisconnected:
      return fmt::format("the vehicle's serial port is gone: {}", f.detail);
  }
  return "unknown link fault";
}

std::string describe(const CommandError& e) {
  switch (e.kind) {
    case CommandError::Kind::kLegacyMode:
      return "the legacy firmware understands motion lines only";
    case CommandError::Kind::kEmpty:
      return "empty command";
    case CommandError::Kind::kBadCharacter:
      return "a byte outside printable ASCII (or a line break) in the command";
    case CommandError::Kind::kRealTimeCharacter:
      return "'!' and '?' act the moment they arrive: use estop() or status_request()";
    case CommandError::Kind::kTooLong:
      return fmt::format("longer than the firmware's {} characters (checksum included)",
                         mecanum_fw::kMaxLine);
    case CommandError::Kind::kRefused:
      return fmt::format("the firmware would answer error:{} ({})", e.firmware_code,
                         error_meaning(e.firmware_code));
  }
  return "unknown command error";
}

VehicleLink::VehicleLink(const VehicleLinkConfig& cfg) : cfg_(sane(cfg)) {}

std::string VehicleLink::motion(const Twist2& body, double t) {
  if (!finite(body)) {
    ++counters_.invalid_motion;  // a controller bug must not become error:2 or a stale motion
    return stop(t);
  }
  if (cfg_.legacy) {
    Twist2 b = body;
    b.omega = std::clamp(b.omega, -kMaxAngularCommand, kMaxAngularCommand);
    return format_legacy_line(encode_legacy(cfg_.legacy_convention, b)) + "\n";
  }
  return queue(CommandKind::kMotion, velocity_line(body), t);
}

std::string VehicleLink::stop(double t) {
  if (cfg_.legacy) return format_legacy_line(encode_legacy(cfg_.legacy_convention, {})) + "\n";
  return queue(CommandKind::kStop, with_checksum("S"), t);
}

std::string VehicleLink::estop(double t) {
  // The thesis' firmware has no E-stop: the zero-speed line is the fastest stop it knows.
  if (cfg_.legacy) return stop(t);
  age(t);
  // Every '!' byte is answered by its own ALARM:1; the oldest unanswered one is the one to age.
  if (estops_.size() < cfg_.max_pending) estops_.push_back(t);
  return "!";
}

std::string VehicleLink::unlock(double t) {
  return cfg_.legacy ? std::string() : queue(CommandKind::kUnlock, with_checksum("$X"), t);
}

std::string VehicleLink::query_version(double t) {
  return cfg_.legacy ? std::string() : queue(CommandKind::kVersion, with_checksum("$I"), t);
}

std::string VehicleLink::status_request(double t) {
  if (cfg_.legacy) return {};
  age(t);
  if (!status_sent_) status_sent_ = t;
  return "?";
}

Expected<std::string, CommandError> VehicleLink::command(std::string_view line, double t) {
  using K = CommandError::Kind;
  if (cfg_.legacy) return Unexpected{CommandError{K::kLegacyMode}};
  if (line.empty()) return Unexpected{CommandError{K::kEmpty}};
  for (char c : line) {
    if (c < 0x20 || c > 0x7E) return Unexpected{CommandError{K::kBadCharacter}};
    if (c == '!' || c == '?') return Unexpected{CommandError{K::kRealTimeCharacter}};
  }
  if (line.size() > mecanum_fw::kMaxLine) return Unexpected{CommandError{K::kTooLong}};
  const std::string full =
      line.find('*') == std::string_view::npos ? with_checksum(line) : std::string(line);
  if (full.size() > mecanum_fw::kMaxLine) return Unexpected{CommandError{K::kTooLong}};
  // The firmware's own parser says what the line is, and whether it would be refused.
  mecanum_fw::Command c{};
  const uint8_t err = mecanum_fw::parse_line(full.data(), static_cast<uint8_t>(full.size()), c);
  if (err != 0) return Unexpected{CommandError{K::kRefused, err}};
  using T = mecanum_fw::CommandType;
  switch (c.type) {
    case T::kLegacy:
    case T::kVelocity:
      return queue(CommandKind::kMotion, full, t);
    case T::kStop:
      return queue(CommandKind::kStop, full, t);
    case T::kUnlock:
      return queue(CommandKind::kUnlock, full, t);
    case T::kListSettings:
      return queue(CommandKind::kListSettings, full, t);
    case T::kSetSetting:
      return queue(CommandKind::kSetting, full, t, c.setting, c.a);
    case T::kVersion:
      return queue(CommandKind::kVersion, full, t);
    case T::kDefaults:
      return queue(CommandKind::kDefaults, full, t);
    case T::kStatus:  // unreachable: '?' was refused above
    case T::kNone:
      break;
  }
  return Unexpected{CommandError{K::kEmpty}};
}

std::string VehicleLink::queue(CommandKind kind, std::string line, double t, int setting,
                               double value) {
  age(t);
  if (pending_.size() >= cfg_.max_pending) {
    // Replies stopped coming while commands kept going out: that is the silent link too.
    silent(t, fmt::format("{} commands without a reply", pending_.size()));
    lose_front(t);
  }
  pending_.push_back({kind, line, t, setting, value});
  ++counters_.sent;
  line += '\n';
  return line;
}

void VehicleLink::receive(std::string_view bytes, double t) {
  if (!bytes.empty()) disconnected_ = false;  // the port is back
  for (char c : bytes) {
    // CR ends a line as LF does: the firmware sends CRLF, and a lost LF then costs no reply.
    if (c == '\n' || c == '\r') {
      if (overlong_)
        handle_garbage(line_, t);
      else if (!line_.empty())
        handle_line(line_, t);
      line_.clear();
      overlong_ = false;
    } else if (line_.size() < cfg_.max_line) {
      line_ += c;
    } else {
      overlong_ = true;  // bounded: the rest of the line is dropped, the line counted as garbage
    }
  }
  age(t);
}

void VehicleLink::report_disconnected(std::string_view why, double t) {
  lose_all(t);
  line_.clear();
  overlong_ = false;
  state_ = FirmwareState::kUnknown;
  motion_ok_ = false;
  estops_.clear();
  status_sent_.reset();
  // The caller may report it every tick while the port is away: one fault per outage.
  if (!std::exchange(disconnected_, true))
    raise({LinkFaultKind::kDisconnected, t, 0, false, std::string(why)});
}

bool VehicleLink::link_ok(double t) const {
  if (fault_) return false;
  if (cfg_.legacy) return true;
  if (!motion_ok_) return false;
  const double limit = cfg_.ack_timeout;
  if (!pending_.empty() && t - pending_.front().sent > limit) return false;
  if (!estops_.empty() && t - estops_.front() > limit) return false;
  if (status_sent_ && t - *status_sent_ > limit) return false;
  return true;
}

void VehicleLink::clear_fault() {
  fault_.reset();
  garbage_times_.clear();
  silent_ = disconnected_ = garbage_spell_ = false;
}

std::vector<LinkEvent> VehicleLink::take_events() {
  std::vector<LinkEvent> out(std::make_move_iterator(events_.begin()),
                             std::make_move_iterator(events_.end()));
  events_.clear();
  return out;
}

std::optional<double> VehicleLink::setting(int id) const {
  if (id < 0 || id >= static_cast<int>(settings_.size())) return std::nullopt;
  return settings_[static_cast<std::size_t>(id)];
}

void VehicleLink::age(double t) {
  if (cfg_.legacy) return;
  const double limit = cfg_.ack_timeout;
  while (!pending_.empty() && t - pending_.front().sent > limit) {
    silent(t, fmt::format("no reply within {:.3f} s to '{}'", limit, pending_.front().line));
    lose_front(t);
  }
  if (!estops_.empty() && t - estops_.front() > limit) {
    silent(t, fmt::format("the E-stop was not confirmed with ALARM within {:.3f} s", limit));
    estops_.clear();
  }
  if (status_sent_ && t - *status_sent_ > limit) {
    silent(t, fmt::format("no status report within {:.3f} s of '?'", limit));
    status_sent_.reset();
  }
}

void VehicleLink::handle_line(std::string_view line, double t) {
  Reply r = parse_reply(line);
  if (r.kind == ReplyKind::kGarbage) return handle_garbage(line, t);
  last_reply_ = t;
  switch (r.kind) {
    case ReplyKind::kOk:
    case ReplyKind::kError: {
      if (pending_.empty()) {
        ++counters_.unmatched;
        reply_event(t, std::move(r));
        return;
      }
      const Pending p = std::move(pending_.front());
      pending_.pop_front();
      silent_ = false;  // the link answers again
      answered(p, std::move(r), t);
      return;
    }
    case ReplyKind::kSetting: {
      settings_[static_cast<std::size_t>(r.setting)] = r.value;
      const bool listing = !pending_.empty() && pending_.front().kind == CommandKind::kListSettings;
      if (!listing) ++counters_.unmatched;
      reply_event(t, std::move(r), listing ? &pending_.front() : nullptr);
      return;
    }
    case ReplyKind::kVersion: {
      version_ = r.text;
      if (!pending_.empty() && pending_.front().kind == CommandKind::kVersion) {
        reply_event(t, std::move(r), &pending_.front());
        return;
      }
      // Not asked for: the start-up banner. The MCU restarted; nothing sent before is answered.
      const std::string version = r.text;
      reply_event(t, std::move(r));
      lose_all(t);
      state_ = FirmwareState::kIdle;
      motion_ok_ = false;
      estops_.clear();
      status_sent_.reset();
      settings_.fill(std::nullopt);
      if (motion_seen_) raise({LinkFaultKind::kReboot, t, 0, false, version});
      return;
    }
    case ReplyKind::kMessage: {
      const bool watchdog = r.text.rfind("link timeout", 0) == 0;
      std::string detail = watchdog ? fmt::format("[MSG:{}]", r.text) : std::string();
      reply_event(t, std::move(r));
      if (watchdog) {
        state_ = FirmwareState::kTimeout;
        raise({LinkFaultKind::kWatchdogTimeout, t, 0, false, std::move(detail)});
      }
      return;
    }
    case ReplyKind::kAlarm: {
      ++counters_.alarms;
      state_ = FirmwareState::kAlarm;
      const bool requested = !estops_.empty();
      if (requested) estops_.pop_front();
      const int code = r.code;
      reply_event(t, std::move(r));
      raise({LinkFaultKind::kAlarm, t, code, requested, {}});
      return;
    }
    case ReplyKind::kStatus:
      ++counters_.status_reports;
      state_ = r.status.state;
      telemetry_ = Telemetry{t, r.status};
      status_sent_.reset();
      reply_event(t, std::move(r));
      return;
    case ReplyKind::kGarbage:
      return;
  }
}

void VehicleLink::answered(const Pending& p, Reply r, double t) {
  if (r.kind == ReplyKind::kOk) {
    ++counters_.acked;
    switch (p.kind) {
      case CommandKind::kMotion:
      case CommandKind::kStop:
        // The firmware is in Run after an acknowledged V (or legacy) line, Idle after S —
        // unless an ALARM came first: the firmware writes its alarm ahead of the oks to
        // lines it received before the '!', and refuses motion once latched, so such
        // an ok is old news and the alarm stands.
        if (state_ != FirmwareState::kAlarm)
          state_ = p.kind == CommandKind::kMotion ? FirmwareState::kRun : FirmwareState::kIdle;
        motion_ok_ = motion_seen_ = true;
        last_motion_ack_ = t;
        break;
      case CommandKind::kUnlock:
        if (state_ == FirmwareState::kAlarm) state_ = FirmwareState::kIdle;
        break;
      case CommandKind::kSetting:
        if (p.setting >= 0 && p.setting < static_cast<int>(settings_.size()))
          settings_[static_cast<std::size_t>(p.setting)] = p.value;
        break;
      case CommandKind::kDefaults:
        settings_.fill(std::nullopt);  // known again after the next $$
        break;
      default:
        break;
    }
    reply_event(t, std::move(r), &p);
    return;
  }
  ++counters_.rejected;
  const int code = r.code;
  if (code == mecanum_fw::kErrAlarm) state_ = FirmwareState::kAlarm;
  reply_event(t, std::move(r), &p);
  if (is_motion(p.kind)) {
    motion_ok_ = false;
    raise({LinkFaultKind::kMotionRejected, t, code, false, p.line});
  }
}

void VehicleLink::handle_garbage(std::string_view line, double t) {
  ++counters_.garbage;
  Reply r;
  r.kind = ReplyKind::kGarbage;
  r.text = printable(line);
  const std::string text = r.text;
  reply_event(t, std::move(r));
  if (cfg_.legacy) return;  // the thesis' firmware may print anything; it is never asked
  // A short garbled line while commands wait is most likely their ok or error:N hit by noise:
  // give that command up, or every later reply would be matched one command too early.
  if (line.size() <= 10 && !pending_.empty()) lose_front(t);
  const std::size_t over = static_cast<std::size_t>(cfg_.garbage_limit) + 1;
  // A whole window without garbage ends a burst (with garbage_limit 0 the count alone cannot).
  if (garbage_times_.empty() || garbage_times_.back() < t - cfg_.garbage_window)
    garbage_spell_ = false;
  garbage_times_.push_back(t);
  while (garbage_times_.front() < t - cfg_.garbage_window || garbage_times_.size() > over)
    garbage_times_.pop_front();  // bounded: only the newest limit + 1 times matter
  if (garbage_times_.size() < over) {
    garbage_spell_ = false;
  } else if (!std::exchange(garbage_spell_, true)) {  // one fault per burst
    raise({LinkFaultKind::kGarbage, t, 0, false,
           fmt::format("more than {} unparseable lines within {:.1f} s, the last '{}'",
                       cfg_.garbage_limit, cfg_.garbage_window, text)});
  }
}

void VehicleLink::lose_front(double t) {
  Pending p = std::move(pending_.front());
  pending_.pop_front();
  ++counters_.lost;
  LinkEvent e;
  e.t = t;
  e.kind = LinkEventKind::kReplyLost;
  e.command = std::move(p.line);
  e.command_kind = p.kind;
  event(std::move(e));
}

void VehicleLink::lose_all(double t) {
  while (!pending_.empty()) lose_front(t);
}

void VehicleLink::silent(double t, std::string detail) {
  motion_ok_ = false;
  if (silent_) return;  // one fault per silent spell, however many commands it swallows
  silent_ = true;
  raise({LinkFaultKind::kSilent, t, 0, false, std::move(detail)});
}

void VehicleLink::raise(LinkFault f) {
  if (!fault_) fault_ = f;
  LinkEvent e;
  e.t = f.t;
  e.kind = LinkEventKind::kFault;
  e.fault = std::move(f);
  event(std::move(e));
}

void VehicleLink::reply_event(double t, Reply r, const Pending* answered) {
  LinkEvent e;
  e.t = t;
  e.kind = LinkEventKind::kReply;
  e.reply = std::move(r);
  if (answered) {
    e.command = answered->line;
    e.command_kind = answered->kind;
  }
  event(std::move(e));
}

void VehicleLink::event(LinkEvent e) {
  if (events_.size() >= cfg_.max_events) {
    events_.pop_front();
    ++counters_.events_dropped;
  }
  events_.push_back(std::move(e));
}

}  // namespace mecanum::io
