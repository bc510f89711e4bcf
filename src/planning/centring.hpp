#pragma once
// Clearance-aware path improvement: an elastic band. Densified vertices are
// pushed across the path up the clearance (away from obstacles and the
// workspace border) where it is below a target, and pulled towards their
// neighbours' midpoint (shorter, even spacing) elsewhere. In a passage
// narrower than twice the target a vertex climbs to where the clearance on
// its normal is largest, which is the middle: the path runs through the
// centre instead of grazing one side.
//
// Every move is tested with the exact clearance (ConfigurationSpace::
// vehicle_clearance) and accepted only if it lowers no adjacent segment's
// min(target, clearance) below what it was: the result is never less safe
// than its input, and stays collision-free whenever the input was.

#include <vector>

#include "core/vec2.hpp"
#include "planning/cspace.hpp"
#include "planning/scene.hpp"

namespace mecanum {

struct CentringOptions {
  double target = kDefaultSafetyMargin;  ///< mm: the clearance sought (the full margin)
  double spacing = 10.0;                 ///< mm between band vertices
  int iterations = 400;                  ///< band sweeps (each bounded, stops early when still)
  double max_time = 1.0;                 ///< s of wall time; can only cut the sweeps short
};

/// The band, then the vertices it no longer needs dropped (a vertex goes when
/// the chord of its neighbours keeps min(target, its clearance - 0.5 mm)).
/// Start and goal stay where they are. Deterministic unless max_time cuts it.
std::vector<Vec2> centre_path(const ConfigurationSpace& space, std::vector<Vec2> path,
                              const CentringOptions& options);

}  // namespace mecanum
