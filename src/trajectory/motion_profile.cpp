#include "trajectory/motion_profile.hpp"

#include <algorithm>

namespace mecanum {

MotionProfile MotionProfile::rest(double duration) {
  MotionProfile p;
  p.duration_ = duration;
  return p;
}

MotionProfile MotionProfile::slowed_by(double f) const {
  MotionProfile out = *this;
  for (auto& s : out.segments_) {
    s.t0 *= f;
    s.v0 /= f;
    s.a0 /= f * f;
    s.j /= f * f * f;
  }
  out.duration_ = duration_ * f;
  out.end_.v /= f;
  out.end_.a /= f * f;
  return out;
}

MotionProfile MotionProfile::window(double t0, double t1) const {
  const AxisState s0 = at(t0);
  Builder b(1.0, {s0.p, 0.0, 0.0});
  b.start_velocity(s0.v);
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    const Segment& seg = segments_[i];
    const double end = i + 1 < segments_.size() ? segments_[i + 1].t0 : duration_;
    const double from = std::max(seg.t0, t0), to = std::min(end, t1);
    if (to > from) b.phase(to - from, seg.a0 + seg.j * (from - seg.t0), seg.j);
  }
  const AxisState s1 = t1 < duration_ ? at(t1) : end_;
  return b.finish(s1);
}

MotionProfile MotionProfile::shifted(double dp) const {
  MotionProfile out = *this;
  for (auto& s : out.segments_) s.p0 += dp;
  out.end_.p += dp;
  return out;
}

MotionProfile::Builder& MotionProfile::Builder::start_velocity(double v0) {
  s_.v = sign_ * v0;
  return *this;
}

MotionProfile::Builder& MotionProfile::Builder::phase(double dt, double a0, double j) {
  if (!(dt > 0.0)) return *this;  // empty phases (e.g. no cruise) leave no segment
  a0 *= sign_;
  j *= sign_;
  segs_.push_back({t_, s_.p, s_.v, a0, j});
  s_.p += dt * (s_.v + dt * (a0 / 2 + dt * j / 6));
  s_.v += dt * (a0 + dt * j / 2);
  s_.a = a0 + dt * j;
  t_ += dt;
  return *this;
}

MotionProfile::Builder& MotionProfile::Builder::append(const MotionProfile& p) {
  for (const Segment& seg : p.segments_) {
    segs_.push_back(
        {t_ + seg.t0, s_.p + sign_ * seg.p0, sign_ * seg.v0, sign_ * seg.a0, sign_ * seg.j});
  }
  t_ += p.duration_;
  s_ = {s_.p + sign_ * p.end_.p, sign_ * p.end_.v, sign_ * p.end_.a};
  return *this;
}

MotionProfile MotionProfile::Builder::finish(AxisState target) {
  MotionProfile p;
  p.segments_ = std::move(segs_);
  p.duration_ = t_;
  p.end_ = target;
  return p;
}

}  // namespace mecanum
