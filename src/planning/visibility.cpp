#include "planning/visibility.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "core/angle.hpp"
#include "planning/planner_util.hpp"

namespace mecanum {
namespace {

using Disc = VisibilityPlanner::Disc;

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
                              const TerminationCondition& stop, PlanResult& out) {
  const ConfigurationSpace& cs = *pb.space;
  detail::Deadline deadline(o.max_time, stop);
  auto& discs = discs_;
  discs.clear();
  for (const auto& c : cs.circles()) discs.push_back({c.centre, c.radius + kEpsilon});
  for (const auto& poly : cs.polygons())
    for (const Vec2& v : poly.points) discs.push_back({v, cs.inflation() + kEpsilon});

  auto& nodes = nodes_;
  nodes.clear();
  nodes.push_back({pb.start, -1, 0});
  nodes.push_back({pb.goal, -1, 0});
  auto& edges = edges_;
  edges.clear();
  auto& on = on_;  // (disc, node) pairs
  on.clear();
  out.path.clear();
  auto add_node = [&](Vec2 p, int disc, double angle) {
    nodes.push_back({p, disc, angle});
    const int id = static_cast<int>(nodes.size() - 1);
    on.emplace_back(disc, id);
    return id;
  };
  auto link = [&](int a, int b) {
    const double len =
        (nodes[static_cast<std::size_t>(a)].p - nodes[static_cast<std::size_t>(b)].p).norm();
    edges.push_back({a, b, len, -1, false});
    edges.push_back({b, a, len, -1, false});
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
  // The deadline is polled per pair, not per disc: with a 1000-vertex polygon one disc's row of
  // pairs costs ~10 ms of segment tests, and a whole phase must not overrun max_time.
  for (std::size_t i = 0; i < discs.size() && !timed_out; ++i) {
    for (std::size_t j = i + 1; j < discs.size() && !(timed_out = deadline.expired()); ++j) {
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
  std::sort(on.begin(), on.end(), [&](const std::pair<int, int>& a, const std::pair<int, int>& b) {
    if (a.first != b.first) return a.first < b.first;
    return wrap_angle_positive(nodes[static_cast<std::size_t>(a.second)].angle) <
           wrap_angle_positive(nodes[static_cast<std::size_t>(b.second)].angle);
  });
  auto& poly = poly_;
  for (std::size_t lo = 0; lo < on.size() && !(timed_out = timed_out || deadline.expired());) {
    std::size_t hi = lo;
    while (hi < on.size() && on[hi].first == on[lo].first) ++hi;
    const std::size_t count = hi - lo;
    const auto i = static_cast<std::size_t>(on[lo].first);
    for (std::size_t k = 0; count >= 2 && k < count; ++k) {
      const int a = on[lo + k].second, b = on[lo + (k + 1) % count].second;
      const double a0 = wrap_angle_positive(nodes[static_cast<std::size_t>(a)].angle);
      double sweep = wrap_angle_positive(nodes[static_cast<std::size_t>(b)].angle) - a0;
      if (sweep < 0) sweep += kTwoPi;
      if (count == 2 && k == 1) break;  // two nodes: both arcs are handled below
      auto try_arc = [&](int from, int to, double start_angle, double sw) {
        poly.clear();
        poly.push_back(nodes[static_cast<std::size_t>(from)].p);
        arc_polyline(discs[i], start_angle, sw, poly);
        for (std::size_t m = 1; m < poly.size(); ++m)
          if (!cs.segment_free(poly[m - 1], poly[m])) return;
        const double len = discs[i].r * std::abs(sw);
        edges.push_back({from, to, len, static_cast<int>(i), sw > 0});
        edges.push_back({to, from, len, static_cast<int>(i), sw < 0});
      };
      try_arc(a, b, a0, sweep);
      if (count == 2) try_arc(a, b, a0, sweep - kTwoPi);  // the other way round
    }
    lo = hi;
  }

  // Adjacency ranges: a counting sort of the edges by their origin (stable,
  // so each node's edges keep the order in which they were found).
  const std::size_t n = nodes.size();
  auto& first = first_edge_;
  first.assign(n + 1, 0);
  for (const Edge& e : edges) ++first[static_cast<std::size_t>(e.from) + 1];
  for (std::size_t v = 0; v < n; ++v) first[v + 1] += first[v];
  csr_.resize(edges.size());
  {
    // prev_edge_ doubles as the fill cursor before Dijkstra needs it.
    auto& cursor = prev_edge_;
    cursor.assign(first.begin(), first.end() - 1);
    for (const Edge& e : edges)
      csr_[static_cast<std::size_t>(cursor[static_cast<std::size_t>(e.from)]++)] = e;
  }

  // Dijkstra from start (0) to goal (1).
  auto& dist = dist_;
  dist.assign(n, std::numeric_limits<double>::infinity());
  auto& prev_edge = prev_edge_;
  prev_edge.assign(n, -1);
  auto& heap = heap_;
  heap.clear();
  const auto later = std::greater<>{};
  dist[0] = 0;
  heap.emplace_back(0.0, 0);
  // A first segment against the start's motion: the way lost braking the opposing
  // part of the velocity and regaining it (PlanningProblem::start_velocity).
  const double speed = pb.start_velocity.norm();
  auto start_cost = [&](const Edge& e) {
    if (!o.charge_start_motion || !(speed > 0) || !(pb.start_acceleration > 0)) return 0.0;
    const Vec2 d = nodes[static_cast<std::size_t>(e.to)].p - pb.start;
    const double len = d.norm();
    if (!(len > 0)) return 0.0;
    const double against = std::max(0.0, -pb.start_velocity.dot(d) / len);
    return 2.0 * speed * against / pb.start_acceleration;
  };
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), later);
    const auto [d, u] = heap.back();
    heap.pop_back();
    if (d > dist[static_cast<std::size_t>(u)]) continue;
    if (u == 1) break;
    ++out.iterations;
    for (std::size_t k = first[static_cast<std::size_t>(u)];
         k < first[static_cast<std::size_t>(u) + 1]; ++k) {
      const Edge& e = csr_[k];
      const double nd = d + e.length + (u == 0 ? start_cost(e) : 0.0);
      if (nd < dist[static_cast<std::size_t>(e.to)]) {
        dist[static_cast<std::size_t>(e.to)] = nd;
        prev_edge[static_cast<std::size_t>(e.to)] = static_cast<int>(k);
        heap.emplace_back(nd, e.to);
        std::push_heap(heap.begin(), heap.end(), later);
      }
    }
  }
  if (o.keep_tree) {
    for (const Edge& e : csr_)
      if (e.arc_disc < 0 && e.to > e.from)
        out.tree.emplace_back(nodes[static_cast<std::size_t>(e.from)].p,
                              nodes[static_cast<std::size_t>(e.to)].p);
  }
  if (!std::isfinite(dist[1])) {
    out.message = timed_out ? "visibility ran out of time building its graph"
                            : "no path exists: start and goal are in different free regions";
    return;
  }
  // Walk back, expanding arcs into their tangent polylines.
  auto& chain = chain_;  // edges, goal first
  chain.clear();
  for (int v = 1; prev_edge[static_cast<std::size_t>(v)] >= 0;
       v = csr_[static_cast<std::size_t>(prev_edge[static_cast<std::size_t>(v)])].from)
    chain.push_back(prev_edge[static_cast<std::size_t>(v)]);
  out.path.push_back(pb.start);
  double length = 0.0;  // dist[1] less a first segment's charge
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    const Edge& e = csr_[static_cast<std::size_t>(*it)];
    length += e.length;
    const Node& u = nodes[static_cast<std::size_t>(e.from)];
    const Node& v = nodes[static_cast<std::size_t>(e.to)];
    if (e.arc_disc < 0) {
      out.path.push_back(v.p);
      continue;
    }
    const Disc& disc = discs[static_cast<std::size_t>(e.arc_disc)];
    double sweep = wrap_angle_positive(v.angle - u.angle);
    if (!e.ccw) sweep -= kTwoPi;
    if (std::abs(sweep) >= kTwoPi) sweep = 0;
    arc_polyline(disc, u.angle, sweep, out.path);
  }
  out.optimal_length = length;
  out.status = PlanStatus::kOk;
}

}  // namespace mecanum
