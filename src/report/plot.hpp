#pragma once
// Small charting layer on cairo: line charts and plan views, written as SVG or
// PNG (chosen by the file extension). Enough for reports, trajectory and
// planning plots; not a general plotting library.

#include <string>
#include <utility>
#include <vector>

#include "core/result.hpp"
#include "core/vec2.hpp"

namespace mecanum::plot {

struct Rgba {
  double r = 0, g = 0, b = 0, a = 1;
};

/// Distinct, colour-blind-friendly series colours (Okabe-Ito).
Rgba palette(std::size_t i);

struct Series {
  Series() = default;
  explicit Series(std::string label_, Rgba color_ = palette(0))
      : label(std::move(label_)), color(color_) {}
  std::string label;         ///< empty: not in the legend
  std::vector<double> x, y;  ///< a NaN in either breaks the line
  Rgba color = palette(0);
  double width = 1.5;
  bool dashed = false;
  bool markers = false;  ///< draw a dot at each point
};

struct Circle {
  Vec2 centre;
  double r;
  Rgba fill, stroke;
  int layer = 0;  ///< higher layers are drawn on top
};

struct Polygon {
  std::vector<Vec2> points;
  Rgba fill, stroke;
  int layer = 0;
};

struct Chart {
  Chart() = default;
  Chart(std::string title_, std::string xlabel_, std::string ylabel_)
      : title(std::move(title_)), xlabel(std::move(xlabel_)), ylabel(std::move(ylabel_)) {}
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  std::vector<Circle> circles;
  std::vector<Polygon> polygons;
  bool equal_aspect = false;  ///< plan views: 1 mm is 1 mm in x and y
  /// Fixed axis range (all four finite), else fitted to the data.
  double xmin = NAN, xmax = NAN, ymin = NAN, ymax = NAN;
};

/// Renders the charts in a grid with `columns` columns; each chart gets a cell of
/// cell_w x cell_h points. ".svg" -> SVG, ".png" -> PNG, anything else is an error.
Result<bool> save(const std::string& path, const std::vector<Chart>& charts, int columns = 1,
                  double cell_w = 640, double cell_h = 400);

/// The same rendering as a PNG in memory (for servers).
Result<std::string> render_png(const std::vector<Chart>& charts, int columns = 1,
                               double cell_w = 640, double cell_h = 400);

}  // namespace mecanum::plot
