#pragma once
// Path shortening for sampling planners' zig-zag paths. Every step keeps the
// path collision-free (each new segment is tested exactly), so the result is
// as safe as the input and never longer.
//
// Clearance: shortcuts pull the path tight against the inflated obstacles, so
// the clearance of a smoothed path is what the configuration space leaves:
// plan with `safety_margin` (it inflates every obstacle further) to keep the
// vehicle that much away from them.

#include <cstdint>
#include <vector>

#include "core/vec2.hpp"
#include "planning/cspace.hpp"

namespace mecanum {

struct SmoothingOptions {
  std::uint64_t seed = 1;
  std::size_t random_shortcuts = 24;  ///< attempts between random points on the path
  int corner_passes = 3;              ///< corner-cutting passes (each bounded)
};

/// Smoothing with its scratch buffers: a Smoother kept between calls (as
/// PlanContext does) shortens paths without allocating once its buffers have
/// grown to the largest path seen. Not thread-safe.
class Smoother {
 public:
  /// 1. greedy: from each vertex jump to the farthest vertex it sees;
  /// 2. random shortcuts between points anywhere on the path (seeded);
  /// 3. drop vertices whose neighbours see each other.
  void shortcut(const ConfigurationSpace& space, std::vector<Vec2>& path,
                const SmoothingOptions& options);
  /// 4. cut corners as deep as free space allows (repeated, bounded passes).
  void tighten(const ConfigurationSpace& space, std::vector<Vec2>& path,
               const SmoothingOptions& options);

 private:
  void greedy(const ConfigurationSpace& space, std::vector<Vec2>& path);
  bool cut_corners(const ConfigurationSpace& space, std::vector<Vec2>& path, int bisection_steps);

  std::vector<Vec2> buf_;
};

/// Steps 1-4 (a fresh Smoother; allocates).
std::vector<Vec2> smooth_path(const ConfigurationSpace& space, std::vector<Vec2> path,
                              const SmoothingOptions& options);

/// Steps 1-3 only: cheap, fixes the homotopy class of the result.
std::vector<Vec2> shortcut_path(const ConfigurationSpace& space, std::vector<Vec2> path,
                                const SmoothingOptions& options);
/// Step 4 only.
std::vector<Vec2> tighten_path(const ConfigurationSpace& space, std::vector<Vec2> path,
                               const SmoothingOptions& options);

}  // namespace mecanum
