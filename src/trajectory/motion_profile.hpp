#pragma once
// A 1-D motion q(t) made of segments of constant jerk (a trapezoid has three
// segments with zero jerk, an S-curve seven). Evaluation is exact polynomial
// arithmetic, clamped outside [0, duration].

#include <vector>

namespace mecanum {

/// Position, velocity, acceleration of one axis at one instant.
struct AxisState {
  double p = 0.0;
  double v = 0.0;
  double a = 0.0;
};

class MotionProfile {
 public:
  struct Segment {
    double t0;  ///< start time
    double p0, v0, a0;
    double j;
  };

  /// A profile that stays at rest at q = 0 for `duration`.
  static MotionProfile rest(double duration = 0.0);

  [[nodiscard]] double duration() const { return duration_; }
  [[nodiscard]] AxisState at(double t) const;
  [[nodiscard]] const AxisState& end() const { return end_; }
  [[nodiscard]] const std::vector<Segment>& segments() const { return segments_; }

  /// The same motion run `factor` times slower (factor >= 1): durations
  /// stretched by factor, v / factor, a / factor^2, j / factor^3.
  [[nodiscard]] MotionProfile slowed_by(double factor) const;

  /// Builds a profile phase by phase, integrating the state exactly.
  class Builder {
   public:
    /// `sign` mirrors the whole motion (for negative distances).
    explicit Builder(double sign = 1.0, AxisState start = {}) : sign_(sign), s_(start) {}
    /// Starts with velocity v0 (in the mirrored sense).
    Builder& start_velocity(double v0);
    /// Appends a phase of `duration` starting with acceleration a0 and constant jerk j.
    Builder& phase(double duration, double a0, double j = 0.0);
    /// Appends a whole profile that starts at rest position 0 with the current
    /// velocity (shifted to the current time and position).
    Builder& append(const MotionProfile& p);
    /// Appends a phase of constant velocity.
    Builder& cruise(double duration) { return phase(duration, 0.0); }
    /// Finishes; the end state is set to `target` (removes rounding drift).
    MotionProfile finish(AxisState target);
    [[nodiscard]] const AxisState& state() const { return s_; }

   private:
    double sign_;
    AxisState s_;
    double t_ = 0.0;
    std::vector<MotionProfile::Segment> segs_;
  };

 private:
  std::vector<Segment> segments_;
  double duration_ = 0.0;
  AxisState end_;
};

}  // namespace mecanum
