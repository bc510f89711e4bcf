#pragma once
#include <utility>
#include <vector>

#include "planning/planner.hpp"

namespace mecanum {

/// Exact shortest path among inflated circles and polygons: a tangent graph.
///
/// The boundary of every inflated obstacle is made of circle arcs (around
/// circle obstacles, and of radius `inflation` around polygon vertices) and
/// straight pieces that are common tangents of neighbouring arcs, so the
/// shortest path consists of common tangents of these circles and arcs along
/// them. Nodes are the tangent points (circles enlarged by kEpsilon so that the
/// path keeps a clearance > 0); edges are the collision-free tangents (exact
/// test) and the arcs between neighbouring tangent points on a circle; Dijkstra
/// finds the optimum. `optimal_length` is that exact length.
///
/// The returned polyline replaces each arc by segments tangent to it (vertices
/// outside the circle, every segment checked), so it never cuts into an
/// obstacle; with arcs split into pieces of at most kArcStep the polyline is
/// longer than the exact path by at most a relative (kArcStep^2 / 12) on its
/// arcs (6.3e-4 for 5 degrees) plus kEpsilon per radian turned.
class VisibilityPlanner final : public Planner {
 public:
  static constexpr double kEpsilon = 1e-3;          ///< mm added to every circle
  static constexpr double kArcStep = 0.0872664626;  ///< rad (5 degrees)
  [[nodiscard]] std::string_view name() const override { return "visibility"; }
  void solve(const PlanningProblem& problem, const PlannerOptions& options,
             const TerminationCondition& stop, PlanResult& out) override;

  struct Disc {
    Vec2 c;
    double r;
  };
  struct Node {
    Vec2 p;
    int disc;      ///< -1 for start and goal
    double angle;  ///< position on its disc
  };
  struct Edge {
    int from, to;
    double length;
    int arc_disc;  ///< -1: straight; else the arc runs on this disc
    bool ccw;      ///< arc direction from `from` to `to`
  };

 private:
  // The graph and Dijkstra's state, kept between solves: cleared, never
  // freed, so that a repeated solve allocates only to grow past earlier ones.
  // Edges are collected in one list and sorted into adjacency ranges (CSR)
  // instead of one vector per node.
  std::vector<Disc> discs_;
  std::vector<Node> nodes_;
  std::vector<Edge> edges_;
  std::vector<Edge> csr_;                ///< edges_ sorted by origin
  std::vector<std::size_t> first_edge_;  ///< per node, its range in csr_
  std::vector<std::pair<int, int>> on_;  ///< (disc, node), sorted by disc then angle
  std::vector<double> dist_;
  std::vector<int> prev_edge_;  ///< into csr_
  std::vector<std::pair<double, int>> heap_;
  std::vector<Vec2> poly_;
  std::vector<int> chain_;
};

}  // namespace mecanum
