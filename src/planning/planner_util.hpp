#pragma once
// Pieces shared by the sampling planners (internal to planning/).

#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include "planning/kdtree.hpp"
#include "planning/planner.hpp"

namespace mecanum::detail {

/// Wall-time budget and the caller's termination condition, both read every
/// 32 calls to keep the clock (and whatever the caller's condition reads) off
/// the hot path. Once expired it stays expired.
class Deadline {
 public:
  explicit Deadline(double seconds, const TerminationCondition& stop = {})
      : start_(std::chrono::steady_clock::now()),
        end_(start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                          std::chrono::duration<double>(seconds))),
        stop_(stop) {}
  bool expired() {
    if (expired_) return true;
    if ((++calls_ & 31u) != 0) return false;
    expired_ = stop_() || std::chrono::steady_clock::now() >= end_;
    return expired_;
  }
  [[nodiscard]] double elapsed_us() const {
    return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_, end_;
  TerminationCondition stop_;
  unsigned calls_ = 0;
  bool expired_ = false;
};

/// Uniform samples in the workspace box.
class Sampler {
 public:
  Sampler(const Workspace& ws, std::uint64_t seed)
      : rng_(seed), x_(ws.xmin, ws.xmax), y_(ws.ymin, ws.ymax), u_(0.0, 1.0) {}
  Vec2 sample() { return {x_(rng_), y_(rng_)}; }
  double uniform() { return u_(rng_); }
  std::mt19937_64& rng() { return rng_; }

 private:
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> x_, y_, u_;
};

/// A tree of configurations: positions in a k-d tree, parent links beside it.
/// Owned by a planner object and clear()ed between searches, so its storage
/// is kept: a search allocates only when it grows past every earlier one.
struct Tree {
  KdTree2 index;
  std::vector<std::int64_t> parent;
  /// Empties the tree for a new search. The first search reserves room for
  /// typical first solutions (a few hundred nodes), so the hot path does not
  /// regrow; reserving here rather than in the constructor keeps a PlanContext
  /// cheap to build (only the planner that runs pays for its trees).
  void clear() {
    index.clear();
    parent.clear();
    if (parent.capacity() < kReserve) {
      index.reserve(kReserve);
      parent.reserve(kReserve);
    }
  }
  static constexpr std::size_t kReserve = 2048;
  std::size_t add(Vec2 p, std::int64_t par) {
    parent.push_back(par);
    return index.insert(p);
  }
  [[nodiscard]] Vec2 at(std::size_t i) const { return index.point(i); }
  [[nodiscard]] std::size_t size() const { return parent.size(); }
  /// Appends node i, its parent, ... the root.
  void append_to_root(std::int64_t i, std::vector<Vec2>& out) const {
    for (auto k = i; k >= 0; k = parent[static_cast<std::size_t>(k)])
      out.push_back(at(static_cast<std::size_t>(k)));
  }
  /// Appends the root ... node i.
  void append_from_root(std::size_t i, std::vector<Vec2>& out) const {
    const auto first = static_cast<std::ptrdiff_t>(out.size());
    append_to_root(static_cast<std::int64_t>(i), out);
    std::reverse(out.begin() + first, out.end());
  }
  void edges(std::vector<std::pair<Vec2, Vec2>>& out) const {
    for (std::size_t i = 0; i < parent.size(); ++i)
      if (parent[i] >= 0) out.emplace_back(at(static_cast<std::size_t>(parent[i])), at(i));
  }
};

/// The point `step` from `from` towards `to`, or `to` itself when closer.
inline Vec2 steer(Vec2 from, Vec2 to, double step, bool& reached) {
  const Vec2 d = to - from;
  const double len = d.norm();
  reached = len <= step;
  return reached ? to : from + d * (step / len);
}

}  // namespace mecanum::detail
