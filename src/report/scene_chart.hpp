#pragma once
// Plan view of a scene: workspace, obstacles (physical and inflated), start and goal.

#include "planning/cspace.hpp"
#include "planning/scene.hpp"
#include "report/plot.hpp"

namespace mecanum::plot {

/// A chart with the scene drawn; add series (paths, trees) to it.
Chart scene_chart(const Scene& scene, const ConfigurationSpace& space, const std::string& title);

/// Appends a polyline as a series.
Series polyline(const std::string& label, const std::vector<Vec2>& pts, Rgba color,
                double width = 2.0);

}  // namespace mecanum::plot
