#include "report/scene_chart.hpp"

#include <cmath>

namespace mecanum::plot {

Chart scene_chart(const Scene& scene, const ConfigurationSpace& cs, const std::string& title) {
  Chart c(title, "x [mm]", "y [mm]");
  c.equal_aspect = true;
  const Workspace& w = scene.workspace;
  const double pad = std::max(cs.inflation(), 0.03 * std::max(w.xmax - w.xmin, w.ymax - w.ymin));
  c.xmin = w.xmin - pad, c.xmax = w.xmax + pad, c.ymin = w.ymin - pad, c.ymax = w.ymax + pad;
  const Rgba inflated{0.95, 0.75, 0.75, 1}, physical{0.45, 0.2, 0.2, 1}, none{0, 0, 0, 0};
  const Rgba edge{0.8, 0.5, 0.5, 1};
  for (const auto& k : cs.circles()) c.circles.push_back({k.centre, k.radius, inflated, edge});
  for (const auto& p : cs.polygons()) {
    // Minkowski sum with a disc, drawn as the union of vertex discs and edge bands.
    const double r = cs.inflation();
    for (std::size_t i = 0; i < p.points.size(); ++i) {
      const Vec2 a = p.points[i], b = p.points[(i + 1) % p.points.size()];
      const Vec2 d = b - a, n = Vec2{-d.y, d.x} / d.norm() * r;
      c.polygons.push_back({{a + n, b + n, b - n, a - n}, inflated, none});
      if (r > 0) c.circles.push_back({a, r, inflated, none});
    }
    c.polygons.push_back({p.points, inflated, none});
  }
  for (const auto& o : scene.obstacles) {
    if (const auto* k = std::get_if<CircleObstacle>(&o))
      c.circles.push_back({k->centre, k->r, physical, physical, 1});
    else
      c.polygons.push_back({std::get<PolygonObstacle>(o).points, physical, physical, 1});
  }
  Series border("", Rgba{0.2, 0.2, 0.2, 1});
  border.x = {w.xmin, w.xmax, w.xmax, w.xmin, w.xmin};
  border.y = {w.ymin, w.ymin, w.ymax, w.ymax, w.ymin};
  border.dashed = true;
  border.width = 1;
  Series ends("start / goal", palette(2));
  ends.markers = true;
  ends.width = 0;
  ends.x = {scene.start.x, scene.goal.x};
  ends.y = {scene.start.y, scene.goal.y};
  c.series = {border, ends};
  return c;
}

Series polyline(const std::string& label, const std::vector<Vec2>& pts, Rgba color, double width) {
  Series s(label, color);
  s.width = width;
  for (const Vec2& p : pts) s.x.push_back(p.x), s.y.push_back(p.y);
  return s;
}

}  // namespace mecanum::plot
