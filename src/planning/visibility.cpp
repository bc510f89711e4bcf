#include "planning/visibility.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "core/angle.hpp"
#include "planning/planner_util.hpp"

namespace mecanum {
namespace {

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
  int to;
  double length;
  int arc_disc;  ///< -1: straight; else the arc runs on this disc
  bool ccw;      ///< arc direction from this node to `to`
};

Vec2 on_disc(const Disc& d, double a) {
  return d.c + Vec2{std::cos(a), std::sin(a)} * d.r;
}

/// Polyline from angle a0 to a0 + sweep (signed) on disc d: points on lines
/// tangent to the circle, so every point lies on or outside it.
void arc_polyline(const Disc& d, double a0, double sweep, std::vector<Vec2>& out) {
  const int n =
      std::max(1, static_cast<int>(std::ceil(std::abs(sweep) / VisibilityPlanner::kArcStep)));
  const double h = sweep / n;
  const double outer = d.r / std::cos(h / 2);  // vertex of two tangents h apart
  for (int k = 0; k < n; ++k)
    out.push_back(d.c + Vec2{std::cos(a0 + (k + 0.5) * h), std::sin(a0 + (k + 0.5) * h)} * outer);
  out.push_back(on_disc(d, a0 + sweep));
}

}  // namespace

void VisibilityPlanner::solve(const PlanningProblem& pb, const PlannerOptions& o,
                              PlanResult& out) const {
  const ConfigurationSpace& cs = *pb.space;
  detail::Deadline deadline(o.max_time);
  std::vector<Disc> discs;
  for (const auto& c : cs.circles()) discs.push_back({c.centre, c.radius + kEpsilon});
  for (const auto& poly : cs.polygons())
    for (const Vec2& v : poly.points) discs.push_back({v, cs.inflation() + kEpsilon});

  std::vector<Node> nodes{{pb.start, -1, 0}, {pb.goal, -1, 0}};
  std::vector<std::vector<Edge>> adj(2);
  std::vector<std::vector<int>> on(discs.size());  // node ids per disc
  auto add_node = [&](Vec2 p, int disc, double angle) {
    nodes.push_back({p, disc, angle});
    adj.emplace_back();
    on[static_cast<std::size_t>(disc)].push_back(static_cast<int>(nodes.size() - 1));
    return static_cast<int>(nodes.size() - 1);
  };
  auto link = [&](int a, int b) {
    const double len =
        (nodes[static_cast<std::size_t>(a)].p - nodes[static_cast<std::size_t>(b)].p).norm();
    adj[static_cast<std::size_t>(a)].push_back({b, len, -1, false});
    adj[static_cast<std::size_t>(b)].push_back({a, len, -1, false});
  };
  // Point-to-disc tangents from start and goal.
  for (int e = 0; e < 2; ++e) {
    const Vec2 p = e == 0 ? pb.start : pb.goal;
    for (std::size_t i = 0; i < discs.size(); ++i) {
      const Vec2 d = p - discs[i].c;
      const double dist = d.norm();
      if (dist <= discs[i].r) continue;
      const double base = std::atan2(d.y, d.x), alpha = std::acos(discs[i].r / dist);
      for (double s : {-1.0, 1.0}) {
        const double a = base + s * alpha;
        const Vec2 t = on_disc(discs[i], a);
        if (cs.point_free(t) && cs.segment_free(p, t)) link(e, add_node(t, static_cast<int>(i), a));
      }
    }
  }
  // Disc-to-disc common tangents: two outer, two inner.
  bool timed_out = false;
  for (std::size_t i = 0; i < discs.size() && !timed_out; ++i) {
    timed_out = deadline.expired();
    for (std::size_t j = i + 1; j < discs.size(); ++j) {
      const Vec2 d = discs[j].c - discs[i].c;
      const double dist = d.norm(), base = std::atan2(d.y, d.x);
      const double ri = discs[i].r, rj = discs[j].r;
      if (dist > std::abs(ri - rj)) {  // outer: both tangent points on the same side
        const double g = std::acos((ri - rj) / dist);
        for (double s : {-1.0, 1.0}) {
          const double a = base + s * g;
          const Vec2 p = on_disc(discs[i], a), q = on_disc(discs[j], a);
          if (cs.point_free(p) && cs.point_free(q) && cs.segment_free(p, q))
            link(add_node(p, static_cast<int>(i), a), add_node(q, static_cast<int>(j), a));
        }
      }
      if (dist > ri + rj) {  // inner: crossing between the discs
        const double g = std::acos((ri + rj) / dist);
        for (double s : {-1.0, 1.0}) {
          const double a = base + s * g;
          const Vec2 p = on_disc(discs[i], a), q = on_disc(discs[j], a + kPi);
          if (cs.point_free(p) && cs.point_free(q) && cs.segment_free(p, q))
            link(add_node(p, static_cast<int>(i), a), add_node(q, static_cast<int>(j), a + kPi));
        }
      }
    }
  }
  // Arcs between neighbouring tangent points of each disc, where free.
  std::vector<Vec2> poly;
  for (std::size_t i = 0; i < discs.size(); ++i) {
    auto& ids = on[i];
    if (ids.size() < 2) continue;
    std::sort(ids.begin(), ids.end(), [&](int a, int b) {
      return wrap_angle_positive(nodes[static_cast<std::size_t>(a)].angle) <
             wrap_angle_positive(nodes[static_cast<std::size_t>(b)].angle);
    });
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const int a = ids[k], b = ids[(k + 1) % ids.size()];
      const double a0 = wrap_angle_positive(nodes[static_cast<std::size_t>(a)].angle);
      double sweep = wrap_angle_positive(nodes[static_cast<std::size_t>(b)].angle) - a0;
      if (sweep < 0) sweep += kTwoPi;
      if (ids.size() == 2 && k == 1) break;  // two nodes: both arcs are handled below
      auto try_arc = [&](int from, int to, double start_angle, double sw) {
        poly.clear();
        poly.push_back(nodes[static_cast<std::size_t>(from)].p);
        arc_polyline(discs[i], start_angle, sw, poly);
        for (std::size_t m = 1; m < poly.size(); ++m)
          if (!cs.segment_free(poly[m - 1], poly[m])) return;
        const double len = discs[i].r * std::abs(sw);
        adj[static_cast<std::size_t>(from)].push_back({to, len, static_cast<int>(i), sw > 0});
        adj[static_cast<std::size_t>(to)].push_back({from, len, static_cast<int>(i), sw < 0});
      };
      try_arc(a, b, a0, sweep);
      if (ids.size() == 2) try_arc(a, b, a0, sweep - kTwoPi);  // the other way round
    }
  }

  // Dijkstra from start (0) to goal (1).
  const std::size_t n = nodes.size();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> prev(n, -1), prev_edge(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  dist[0] = 0;
  heap.push({0, 0});
  while (!heap.empty()) {
    const auto [d, u] = heap.top();
    heap.pop();
    if (d > dist[static_cast<std::size_t>(u)]) continue;
    if (u == 1) break;
    ++out.iterations;
    const auto& edges = adj[static_cast<std::size_t>(u)];
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const Edge& e = edges[k];
      const double nd = d + e.length;
      if (nd < dist[static_cast<std::size_t>(e.to)]) {
        dist[static_cast<std::size_t>(e.to)] = nd;
        prev[static_cast<std::size_t>(e.to)] = u;
        prev_edge[static_cast<std::size_t>(e.to)] = static_cast<int>(k);
        heap.push({nd, e.to});
      }
    }
  }
  if (o.keep_tree) {
    for (std::size_t u = 0; u < n; ++u)
      for (const Edge& e : adj[u])
        if (e.arc_disc < 0 && static_cast<std::size_t>(e.to) > u)
          out.tree.emplace_back(nodes[u].p, nodes[static_cast<std::size_t>(e.to)].p);
  }
  if (!std::isfinite(dist[1])) {
    out.message = timed_out ? "visibility ran out of time building its graph"
                            : "no path exists: start and goal are in different free regions";
    return;
  }
  // Walk back, expanding arcs into their tangent polylines.
  std::vector<int> chain;
  for (int v = 1; v >= 0; v = prev[static_cast<std::size_t>(v)]) chain.push_back(v);
  std::reverse(chain.begin(), chain.end());
  out.path = {pb.start};
  for (std::size_t k = 1; k < chain.size(); ++k) {
    const int u = chain[k - 1], v = chain[k];
    const Edge& e = adj[static_cast<std::size_t>(u)]
                       [static_cast<std::size_t>(prev_edge[static_cast<std::size_t>(v)])];
    if (e.arc_disc < 0) {
      out.path.push_back(nodes[static_cast<std::size_t>(v)].p);
      continue;
    }
    const Disc& disc = discs[static_cast<std::size_t>(e.arc_disc)];
    const double a0 = nodes[static_cast<std::size_t>(u)].angle;
    double sweep = wrap_angle_positive(nodes[static_cast<std::size_t>(v)].angle - a0);
    if (!e.ccw) sweep -= kTwoPi;
    if (std::abs(sweep) >= kTwoPi) sweep = 0;
    arc_polyline(disc, a0, sweep, out.path);
  }
  out.optimal_length = dist[1];
  out.status = PlanStatus::kOk;
}

}  // namespace mecanum
