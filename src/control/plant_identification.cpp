#include "control/plant_identification.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "core/angle.hpp"
#include "core/vec2.hpp"

namespace mecanum {

namespace {

// ---------------------------------------------------------------- parsing

/// Fields of one CSV line (no quoting in log.csv); a CRLF line end is accepted.
std::vector<std::string> split(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

/// A finite number, or nullopt when empty; an error text otherwise.
Result<std::optional<double>> number(const std::string& s) {
  using R = Result<std::optional<double>>;
  if (s.empty()) return R::ok(std::nullopt);
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return R::fail(fmt::format("'{}' is not a number", s));
  if (!std::isfinite(v)) return R::fail(fmt::format("'{}' is not finite", s));
  return R::ok(v);
}

constexpr const char* kColumns[] = {
    "t",           "vx_cmd",      "vy_cmd",    "omega_cmd",  "x_tracker",    "y_tracker",
    "phi_tracker", "t_telemetry", "vx_ramped", "vy_ramped",  "omega_ramped", "wheel_1",
    "wheel_2",     "wheel_3",     "wheel_4",   "x_odometry", "y_odometry",   "phi_odometry"};
constexpr std::size_t kRequired = 4;  ///< t and the command: never empty

// ---------------------------------------------------------------- signals

/// Linear interpolation of samples (t ascending) at time x, clamped at the ends.
template <class T, class Lerp>
T interpolate(const std::vector<double>& t, const std::vector<T>& v, double x, Lerp lerp) {
  if (x <= t.front()) return v.front();
  if (x >= t.back()) return v.back();
  const std::size_t i =
      static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), x) - t.begin());
  const double f = (x - t[i - 1]) / (t[i] - t[i - 1]);
  return lerp(v[i - 1], v[i], f);
}

Vec2 lerp2(Vec2 a, Vec2 b, double f) {
  return a + (b - a) * f;
}

Pose2 lerp_pose(const Pose2& a, const Pose2& b, double f) {
  return {a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f,
          wrap_angle(a.phi + angle_diff(b.phi, a.phi) * f)};
}

/// The firmware's translation ramp on the command (held between ticks): at
/// most `accel` mm/s^2, the direction of the change kept.
std::vector<Vec2> ramp(const PlantLog& log, double accel) {
  std::vector<Vec2> r(log.t.size());
  for (std::size_t k = 1; k < log.t.size(); ++k) {
    const double dt = log.t[k] - log.t[k - 1];
    const Vec2 d = log.command[k - 1].linear() - r[k - 1];
    const double n = d.norm(), step = accel * dt;
    r[k] = r[k - 1] + (n > step ? d * (step / n) : d);
  }
  return r;
}

/// First-order lag of a piecewise-linear input (exact per interval).
std::vector<Vec2> lag(const std::vector<double>& t, const std::vector<Vec2>& u, double tau) {
  if (tau <= 0) return u;
  std::vector<Vec2> y(u.size());
  y[0] = u[0];
  for (std::size_t k = 1; k < u.size(); ++k) {
    const double h = t[k] - t[k - 1], e = std::exp(-h / tau);
    const Vec2 s = (u[k] - u[k - 1]) * (1.0 / std::max(h, 1e-9));
    y[k] = u[k] - s * tau + (y[k - 1] - u[k - 1] + s * tau) * e;
  }
  return y;
}

/// The firmware's wheel speed loop on the ramped twist `r` (host time grid `t`),
/// simulated tick by tick as the firmware runs it: the speed measured as the
/// counts of the last tick, a PI on its error (no feed-forward), the motor a
/// first-order lag of `tau` behind gain x PWM. Linear, so it runs on the body
/// twist's vx and vy directly. Returns, at every tick, the measured speed (what
/// a report's W says) and the distance the wheels made (what moves the body).
struct SpeedLoop {
  std::vector<double> t;
  std::vector<Vec2> measured, distance;
};

SpeedLoop speed_loop(const std::vector<double>& t, const std::vector<Vec2>& r,
                     const WheelSpeedLoop& loop, double tau) {
  SpeedLoop out;
  const double h = loop.tick, e = std::exp(-h / tau);
  Vec2 w, integral, meas, dist;
  for (double now = t.front(); now <= t.back(); now += h) {
    out.t.push_back(now);
    out.measured.push_back(meas);
    out.distance.push_back(dist);
    const Vec2 err = interpolate(t, r, now, lerp2) - meas;
    integral += err;
    const Vec2 target = (err * loop.kp + integral * (loop.ki * h)) * loop.gain;
    // Exact over the tick with the PWM held: speed and distance.
    const Vec2 travelled = target * h + (w - target) * (tau * (1 - e));
    w = target + (w - target) * e;
    dist += travelled;
    meas = travelled * (1.0 / h);
  }
  return out;
}

/// An evenly thinned index set of at most `limit` of n (bounded cost).
std::vector<std::size_t> thin(std::size_t n, std::size_t limit) {
  std::vector<std::size_t> idx;
  const double step = n > limit ? static_cast<double>(n) / static_cast<double>(limit) : 1.0;
  for (double x = 0; x < static_cast<double>(n); x += step)
    idx.push_back(static_cast<std::size_t>(x));
  return idx;
}

/// s over which a tracker velocity is differenced: 0.3 s brings the tracker's
/// 1 mm noise to ~5 mm/s (0.1 s left the delay's cost minimum +-10 ms wide).
constexpr double kTrackerWindow = 0.3;
constexpr double kSlipSegment = 0.5;  ///< s of odometry per slip increment

struct TrackerVelocity {
  double t_lo, t_hi;  ///< host times of the two poses differenced
  Vec2 body;          ///< vehicle frame, mm/s
};

/// Drops reflections: a pose farther than 10 mm from the median of its six
/// neighbours (0.03 s either side at 100 Hz: the vehicle moves at most ~20 mm).
void drop_reflections(std::vector<double>& t, std::vector<Pose2>& p) {
  constexpr std::size_t kHalf = 3;
  std::vector<bool> keep(t.size(), true);
  for (std::size_t i = 0; i < t.size(); ++i) {
    std::vector<double> xs, ys;
    for (std::size_t j = i >= kHalf ? i - kHalf : 0; j < std::min(t.size(), i + kHalf + 1); ++j)
      if (j != i) {
        xs.push_back(p[j].x);
        ys.push_back(p[j].y);
      }
    if (xs.size() < 2) continue;
    std::nth_element(xs.begin(), xs.begin() + static_cast<std::ptrdiff_t>(xs.size() / 2), xs.end());
    std::nth_element(ys.begin(), ys.begin() + static_cast<std::ptrdiff_t>(ys.size() / 2), ys.end());
    keep[i] = std::hypot(p[i].x - xs[xs.size() / 2], p[i].y - ys[ys.size() / 2]) <= 10.0;
  }
  std::size_t k = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (keep[i]) {
      t[k] = t[i];
      p[k++] = p[i];
    }
  t.resize(k);
  p.resize(k);
}

std::vector<TrackerVelocity> tracker_velocities(const std::vector<double>& t,
                                                const std::vector<Pose2>& p) {
  std::vector<TrackerVelocity> out;
  std::size_t hi = 0;
  for (std::size_t lo = 0; lo < t.size(); ++lo) {
    hi = std::max(hi, lo);
    while (hi < t.size() && t[hi] - t[lo] < kTrackerWindow) ++hi;
    if (hi >= t.size()) break;
    if (t[hi] - t[lo] > 2 * kTrackerWindow) continue;  // a gap: no velocity across it
    const double phi = wrap_angle(p[lo].phi + angle_diff(p[hi].phi, p[lo].phi) / 2);
    const Vec2 v = (p[hi].position() - p[lo].position()) * (1.0 / (t[hi] - t[lo]));
    out.push_back({t[lo], t[hi], rotate(v, -phi)});
  }
  return out;
}

}  // namespace

Result<PlantLog> parse_plant_log(std::istream& in) {
  using R = Result<PlantLog>;
  std::string line;
  if (!std::getline(in, line)) return R::fail("the log is empty (no header line)");
  if (line.size() > kMaxPlantLogLine) return R::fail("the header line is too long");
  const std::vector<std::string> header = split(line);
  std::map<std::string, std::size_t> at;
  for (std::size_t i = 0; i < header.size(); ++i) at[header[i]] = i;
  std::vector<std::size_t> col;
  std::vector<std::string> missing;
  for (const char* c : kColumns) {
    if (auto it = at.find(c); it != at.end())
      col.push_back(it->second);
    else
      missing.push_back(c);
  }
  if (!missing.empty())
    return R::fail(
        fmt::format("the log lacks the column(s) {} (a log.csv of `mecanum sim|run|serve`, "
                    "docs/report-format.md)",
                    fmt::join(missing, ", ")));
  PlantLog log;
  std::size_t row = 1;
  double last_report = -std::numeric_limits<double>::infinity();
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    if (row > kMaxPlantLogRows)
      return R::fail(fmt::format("the log has more than {} rows", kMaxPlantLogRows - 1));
    if (line.size() > kMaxPlantLogLine)
      return R::fail(fmt::format("row {}: the line is too long", row));
    const std::vector<std::string> f = split(line);
    if (f.size() != header.size())
      return R::fail(
          fmt::format("row {}: {} fields, the header has {}", row, f.size(), header.size()));
    std::array<std::optional<double>, std::size(kColumns)> v{};
    for (std::size_t c = 0; c < col.size(); ++c) {
      auto n = number(f[col[c]]);
      if (!n) return R::fail(fmt::format("row {}, column {}: {}", row, kColumns[c], n.error()));
      if (c < kRequired && !*n)
        return R::fail(fmt::format("row {}, column {}: empty", row, kColumns[c]));
      v[c] = *n;
    }
    if (!log.t.empty() && *v[0] < log.t.back())
      return R::fail(
          fmt::format("row {}: time goes backwards ({} after {})", row, *v[0], log.t.back()));
    log.t.push_back(*v[0]);
    log.command.push_back({*v[1], *v[2], *v[3]});
    if (v[4] && v[5] && v[6])
      log.tracker.emplace_back(Pose2{*v[4], *v[5], *v[6]});
    else
      log.tracker.emplace_back(std::nullopt);
    const bool report =
        std::all_of(v.begin() + 7, v.end(), [](const auto& x) { return x.has_value(); });
    if (report && *v[7] > last_report) {
      last_report = *v[7];
      log.reports.push_back({*v[7],
                             {*v[8], *v[9], *v[10]},
                             {*v[11], *v[12], *v[13], *v[14]},
                             {*v[15], *v[16], *v[17]}});
    }
  }
  if (in.bad()) return R::fail("cannot read the log");
  return R::ok(std::move(log));
}

Result<PlantModel> identify_plant(const PlantLog& log, const MecanumConfig& kinematics,
                                  const WheelSpeedLoop& loop, const LinkTiming& link) {
  using R = Result<PlantModel>;
  PlantModel m;
  const std::size_t n = log.t.size();
  if (n < 2 || log.command.size() != n || log.tracker.size() != n)
    return R::fail("the log is too short (fewer than 2 rows)");
  for (std::size_t k = 1; k < n; ++k)
    if (std::hypot(log.command[k - 1].vx, log.command[k - 1].vy) > 1.0)
      m.moving_s += log.t[k] - log.t[k - 1];
  std::vector<double> tt;
  std::vector<Pose2> tp;
  for (std::size_t k = 0; k < n; ++k)
    if (log.tracker[k]) {
      tt.push_back(log.t[k]);
      tp.push_back(*log.tracker[k]);
    }
  drop_reflections(tt, tp);
  m.reports = log.reports.size();
  m.tracker_samples = tt.size();
  if (m.moving_s < 2.0 || m.reports < 20 || m.tracker_samples < 50)
    return R::fail(fmt::format(
        "the log is too short to identify the plant: {:.1f} s of commanded motion (need 2), {} "
        "status reports (need 20), {} tracker poses (need 50)",
        m.moving_s, m.reports, m.tracker_samples));

  const std::vector<std::size_t> rep = thin(log.reports.size(), 5000);
  auto v2 = [](const Twist2& w) { return w.linear(); };
  const auto& t = log.t;

  // 1. Ramp and round trip: the reported ramped twist is the ramped command, D late.
  std::vector<double> accels;
  for (double a = 100; a <= 20000 * 1.0001; a *= 1.15) accels.push_back(a);
  accels.push_back(1e9);  // no ramp at all
  auto ramp_cost = [&](const std::vector<Vec2>& r, double d) {
    double c = 0;
    for (std::size_t j : rep) {
      const auto& q = log.reports[j];
      c += (v2(q.ramped) - interpolate(t, r, q.t - d, lerp2)).norm_sq();
    }
    return c;
  };
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_per_accel;
  for (double a : accels) {
    const std::vector<Vec2> r = ramp(log, a);
    double best_a = std::numeric_limits<double>::infinity();
    for (double d = 0; d <= 0.3 + 1e-9; d += 0.0025) {
      const double c = ramp_cost(r, d);
      best_a = std::min(best_a, c);
      if (c < best) {
        best = c;
        m.round_trip = d;
        m.ramp_accel = a;
      }
    }
    best_per_accel.push_back(best_a);
  }
  // A ramp the command never reached fits as well as none: report the least that fits.
  m.ramp_reached = best_per_accel.back() > 1.05 * best;
  if (!m.ramp_reached)
    for (std::size_t i = 0; i < accels.size(); ++i)
      if (best_per_accel[i] <= 1.05 * best) {
        m.ramp_accel = accels[i];
        break;
      }
  m.ramp_rms = std::sqrt(best / static_cast<double>(rep.size()));
  m.radio_latency = std::max(0.0, (m.round_trip - link.overhead) / 2);
  const std::vector<Vec2> ramped = ramp(log, m.ramp_accel);

  // 2. Wheels: their body twist (forward kinematics of the measured wheel
  // speeds) behind the ramped command, as the equivalent first-order lag (what
  // the drive loop sees) and as the motors' own lag inside the firmware's
  // speed loop (what the vehicle is made of).
  std::vector<Vec2> measured(log.reports.size());
  for (std::size_t j = 0; j < log.reports.size(); ++j)
    measured[j] = forward_kinematics(kinematics, log.reports[j].wheel_speed).linear();
  best = std::numeric_limits<double>::infinity();
  for (double tau = 0; tau <= 0.3 + 1e-9; tau += 0.0025) {
    const std::vector<Vec2> y = lag(t, ramped, tau);
    double c = 0;
    for (std::size_t j : rep)
      c += (measured[j] - interpolate(t, y, log.reports[j].t - m.round_trip, lerp2)).norm_sq();
    if (c < best) {
      best = c;
      m.wheel_lag = tau;
    }
  }
  best = std::numeric_limits<double>::infinity();
  for (double tau = 0.005; tau <= 0.3 + 1e-9; tau += 0.0025) {
    const SpeedLoop sl = speed_loop(t, ramped, loop, tau);
    double c = 0;
    for (std::size_t j : rep)
      c += (measured[j] - interpolate(sl.t, sl.measured, log.reports[j].t - m.round_trip, lerp2))
               .norm_sq();
    if (c < best) {
      best = c;
      m.motor_tau = tau;
    }
  }
  m.wheel_rms = std::sqrt(best / static_cast<double>(rep.size()));
  const SpeedLoop wheels = speed_loop(t, ramped, loop, m.motor_tau);

  // 3. Command -> tracker: the tracker's velocity (differenced over 0.1 s) is
  // the wheels' motion over the same 0.1 s, late and scaled by slip.
  const auto& integral = wheels.distance;
  const std::vector<TrackerVelocity> tv = tracker_velocities(tt, tp);
  if (tv.size() < 20) return R::fail("too few tracker poses without gaps to difference");
  const std::vector<std::size_t> sel = thin(tv.size(), 20000);
  best = std::numeric_limits<double>::infinity();
  for (double s = 0; s <= 0.4 + 1e-9; s += 0.0025) {
    double mx2 = 0, my2 = 0, xm = 0, ym = 0, xx = 0, yy = 0;
    for (std::size_t i : sel) {
      const TrackerVelocity& v = tv[i];
      const Vec2 model = (interpolate(wheels.t, integral, v.t_hi - s, lerp2) -
                          interpolate(wheels.t, integral, v.t_lo - s, lerp2)) *
                         (1.0 / (v.t_hi - v.t_lo));
      mx2 += model.x * model.x;
      my2 += model.y * model.y;
      xm += v.body.x * model.x;
      ym += v.body.y * model.y;
      xx += v.body.x * v.body.x;
      yy += v.body.y * v.body.y;
    }
    // Residual after the best scale per axis: sum v^2 - (sum v m)^2 / sum m^2.
    const double c = xx - (mx2 > 0 ? xm * xm / mx2 : 0) + yy - (my2 > 0 ? ym * ym / my2 : 0);
    if (c < best) {
      best = c;
      m.command_to_tracker = s;
    }
  }
  m.tracker_rms = std::sqrt(std::max(best, 0.0) / static_cast<double>(sel.size()));
  m.tracker_latency = m.command_to_tracker - m.radio_latency;

  // 4. Slip: tracker vs odometry displacement over 0.5 s segments (vehicle
  // frame), the tracker pose taken at the moment the odometry describes.
  const double shift = m.command_to_tracker - m.round_trip;  // report time -> tracker time
  double fo = 0, foo = 0, so = 0, soo = 0, ro = 0, roo = 0;
  std::size_t j0 = 0;
  for (std::size_t j = 1; j < log.reports.size(); ++j) {
    const auto& a = log.reports[j0];
    const auto& b = log.reports[j];
    if (b.t - a.t < kSlipSegment) continue;
    j0 = j;
    if (a.t + shift < tt.front() || b.t + shift > tt.back()) continue;
    const Pose2 pa = interpolate(tt, tp, a.t + shift, lerp_pose);
    const Pose2 pb = interpolate(tt, tp, b.t + shift, lerp_pose);
    const double oh = a.odometry.phi + angle_diff(b.odometry.phi, a.odometry.phi) / 2;
    const double th = pa.phi + angle_diff(pb.phi, pa.phi) / 2;
    const Vec2 od = rotate(b.odometry.position() - a.odometry.position(), -oh);
    const Vec2 tr = rotate(pb.position() - pa.position(), -th);
    fo += od.x * tr.x;
    foo += od.x * od.x;
    so += od.y * tr.y;
    soo += od.y * od.y;
    const double dphi_o = angle_diff(b.odometry.phi, a.odometry.phi);
    ro += dphi_o * angle_diff(pb.phi, pa.phi);
    roo += dphi_o * dphi_o;
  }
  // Without motion along an axis its efficiency stays 1 (nothing to tell).
  if (foo > 100.0) m.forward_efficiency = fo / foo;
  if (soo > 100.0) m.sideways_efficiency = so / soo;
  if (roo > 0.01) m.rotation_efficiency = ro / roo;
  return R::ok(m);
}

PlantPrediction predict_plant(const PlantLog& log, const MecanumConfig& kinematics,
                              const PlantModel& model, const WheelSpeedLoop& loop) {
  PlantPrediction p;
  if (log.t.size() < 2) return p;
  const std::vector<Vec2> r = ramp(log, model.ramp_accel);
  const SpeedLoop y = speed_loop(log.t, r, loop, std::max(model.motor_tau, 1e-3));
  for (const auto& q : log.reports) {
    p.t.push_back(q.t);
    const Vec2 rr = interpolate(log.t, r, q.t - model.round_trip, lerp2);
    const Vec2 yy = interpolate(y.t, y.measured, q.t - model.round_trip, lerp2);
    p.ramped.push_back({rr.x, rr.y, 0});
    p.wheels.push_back({yy.x, yy.y, 0});
    p.ramped_measured.push_back(q.ramped);
    p.wheels_measured.push_back(forward_kinematics(kinematics, q.wheel_speed));
  }
  return p;
}

}  // namespace mecanum
