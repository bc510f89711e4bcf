#include "safety/detected_obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace mecanum::safety {

std::vector<Obstacle> detected_obstacles(const std::vector<ObstaclePoint>& points, Vec2 vehicle,
                                         double inflation, const DetectedObstacleConfig& cfg) {
  std::map<std::pair<long, long>, std::vector<Vec2>> cells;
  for (const ObstaclePoint& q : points)
    cells[{std::lround(std::floor(q.p.x / cfg.cell)), std::lround(std::floor(q.p.y / cfg.cell))}]
        .push_back(q.p);
  std::vector<CircleObstacle> circles;
  for (const auto& [key, pts] : cells) {
    Vec2 centre{};
    for (const Vec2& p : pts) centre += p;
    centre = centre / static_cast<double>(pts.size());
    double r = 0;
    for (const Vec2& p : pts) r = std::max(r, (p - centre).norm());
    r += cfg.point_radius;
    const double room = (centre - vehicle).norm() - inflation - 1.0;
    if (room < 1.0) continue;
    circles.push_back({centre, std::min(r, room)});
  }
  std::sort(circles.begin(), circles.end(), [&](const auto& a, const auto& b) {
    return (a.centre - vehicle).norm() - a.r < (b.centre - vehicle).norm() - b.r;
  });
  if (circles.size() > cfg.max_obstacles) circles.resize(cfg.max_obstacles);
  return {circles.begin(), circles.end()};
}

}  // namespace mecanum::safety
