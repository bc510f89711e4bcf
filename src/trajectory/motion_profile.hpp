#pragma once
// A 1-D motion q(t) made of segments of constant jerk (a trapezoid has three
// segments with zero jerk, an S-curve seven). Evaluation is exact polynomial
// arithmetic, clamped outside [0, duration].

#include <algorithm>
#include <array>
#include <cstddef>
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

  /// Segment storage without a heap allocation for the common case (a single
  /// trapezoid or S-curve has at most 7 segments); longer profiles (paths
  /// through via points) spill to the heap.
  class Segments {
   public:
    static constexpr std::size_t kInline = 7;
    Segments() = default;
    // Copies touch only the used part of the inline buffer.
    Segments(const Segments& o) : heap_(o.heap_), n_(o.n_) {
      if (heap_.empty()) std::copy(o.inline_.begin(), o.inline_.begin() + n_, inline_.begin());
    }
    Segments(Segments&& o) noexcept : heap_(std::move(o.heap_)), n_(o.n_) {
      if (heap_.empty()) std::copy(o.inline_.begin(), o.inline_.begin() + n_, inline_.begin());
    }
    Segments& operator=(const Segments& o) {
      if (this != &o) *this = Segments(o);
      return *this;
    }
    Segments& operator=(Segments&& o) noexcept {
      heap_ = std::move(o.heap_);
      n_ = o.n_;
      if (heap_.empty()) std::copy(o.inline_.begin(), o.inline_.begin() + n_, inline_.begin());
      return *this;
    }
    void push_back(const Segment& s) {
      if (heap_.empty() && n_ < kInline) {
        inline_[n_++] = s;
        return;
      }
      if (heap_.empty()) heap_.assign(inline_.begin(), inline_.begin() + n_);
      heap_.push_back(s);
      ++n_;
    }
    [[nodiscard]] const Segment* begin() const {
      return heap_.empty() ? inline_.data() : heap_.data();
    }
    [[nodiscard]] const Segment* end() const { return begin() + n_; }
    [[nodiscard]] Segment* begin() { return heap_.empty() ? inline_.data() : heap_.data(); }
    [[nodiscard]] Segment* end() { return begin() + n_; }
    [[nodiscard]] std::size_t size() const { return n_; }
    [[nodiscard]] bool empty() const { return n_ == 0; }
    const Segment& operator[](std::size_t i) const { return begin()[i]; }

   private:
    std::array<Segment, kInline> inline_;  // only [0, n_) is ever read
    std::vector<Segment> heap_;
    std::size_t n_ = 0;
  };

  /// A profile that stays at rest at q = 0 for `duration`.
  static MotionProfile rest(double duration = 0.0);

  [[nodiscard]] double duration() const { return duration_; }
  [[nodiscard]] AxisState at(double t) const {
    if (segments_.empty() || !(t < duration_)) return end_;  // also NaN: never extrapolate
    if (t < 0.0) t = 0.0;
    const Segment& s = segments_[segment_index(t)];
    const double dt = t - s.t0;
    return {s.p0 + dt * (s.v0 + dt * (s.a0 / 2 + dt * s.j / 6)), s.v0 + dt * (s.a0 + dt * s.j / 2),
            s.a0 + dt * s.j};
  }
  [[nodiscard]] const AxisState& end() const { return end_; }
  [[nodiscard]] const Segments& segments() const { return segments_; }

  /// The same motion run `factor` times slower (factor >= 1): durations
  /// stretched by factor, v / factor, a / factor^2, j / factor^3.
  [[nodiscard]] MotionProfile slowed_by(double factor) const;
  /// The part of the motion between t0 and t1 (0 <= t0 <= t1 <= duration),
  /// re-timed to start at 0; positions unchanged.
  [[nodiscard]] MotionProfile window(double t0, double t1) const;
  /// The same motion moved by dp in position.
  [[nodiscard]] MotionProfile shifted(double dp) const;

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
    Segments segs_;
  };

 private:
  [[nodiscard]] std::size_t segment_index(double t) const {
    const Segment* first = segments_.begin();
    const std::size_t n = segments_.size();
    std::size_t i = 0;
    if (n <= 16) {  // few segments: a linear scan beats binary search
      while (i + 1 < n && first[i + 1].t0 <= t) ++i;
      return i;
    }
    const Segment* it = std::upper_bound(first, first + n, t,
                                         [](double x, const Segment& seg) { return x < seg.t0; });
    return it == first ? 0 : static_cast<std::size_t>(it - first - 1);
  }

  Segments segments_;
  double duration_ = 0.0;
  AxisState end_;
};

}  // namespace mecanum
