#include "report/plot.hpp"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace mecanum::plot {
namespace {

struct Range {
  double lo = std::numeric_limits<double>::infinity(),
         hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  [[nodiscard]] bool valid() const { return lo <= hi; }
};

/// A "nice" tick step (1, 2, 5 x 10^k) giving about `target` ticks over span.
double nice_step(double span, int target) {
  const double raw = span / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

void set_color(cairo_t* cr, const Rgba& c) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a);
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size, double align_x,
          double align_y, bool bold = false, bool vertical = false) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  if (vertical) cairo_rotate(cr, -M_PI / 2);
  cairo_move_to(cr, -e.width * align_x - e.x_bearing, -e.height * align_y - e.y_bearing);
  cairo_show_text(cr, s.c_str());
  cairo_restore(cr);
}

std::string tick_label(double v, double step) {
  if (std::abs(v) < step * 1e-6) v = 0;
  const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
  return fmt::format("{:.{}f}", v, decimals);
}

void draw_chart(cairo_t* cr, const Chart& c, double x0, double y0, double w, double h) {
  const double left = 64, right = 16, top = c.title.empty() ? 14 : 30, bottom = 44;
  double px = x0 + left, py = y0 + top, pw = w - left - right, ph = h - top - bottom;
  Range rx, ry;
  for (const auto& s : c.series) {
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) rx.add(s.x[i]), ry.add(s.y[i]);
    }
  }
  for (const auto& k : c.circles) {
    rx.add(k.centre.x - k.r), rx.add(k.centre.x + k.r), ry.add(k.centre.y - k.r),
        ry.add(k.centre.y + k.r);
  }
  for (const auto& p : c.polygons)
    for (const auto& q : p.points) rx.add(q.x), ry.add(q.y);
  if (std::isfinite(c.xmin) && std::isfinite(c.xmax)) rx = {c.xmin, c.xmax};
  if (std::isfinite(c.ymin) && std::isfinite(c.ymax)) ry = {c.ymin, c.ymax};
  if (!rx.valid()) rx = {0, 1};
  if (!ry.valid()) ry = {0, 1};
  if (rx.hi - rx.lo < 1e-12) rx.lo -= 0.5, rx.hi += 0.5;
  if (ry.hi - ry.lo < 1e-12) ry.lo -= 0.5, ry.hi += 0.5;
  if (!std::isfinite(c.ymin)) {  // a little air around the data
    const double pad = 0.05 * (ry.hi - ry.lo);
    ry.lo -= pad, ry.hi += pad;
  }
  if (c.equal_aspect && !std::isfinite(c.xmin)) {
    const double pad = 0.05 * (rx.hi - rx.lo);
    rx.lo -= pad, rx.hi += pad;
  }
  if (c.equal_aspect) {  // shrink the plot box to keep 1:1
    const double sx = pw / (rx.hi - rx.lo), sy = ph / (ry.hi - ry.lo), s = std::min(sx, sy);
    const double nw = s * (rx.hi - rx.lo), nh = s * (ry.hi - ry.lo);
    px += (pw - nw) / 2, py += (ph - nh) / 2, pw = nw, ph = nh;
  }
  auto X = [&](double v) { return px + (v - rx.lo) / (rx.hi - rx.lo) * pw; };
  auto Y = [&](double v) { return py + ph - (v - ry.lo) / (ry.hi - ry.lo) * ph; };

  // Frame, grid, ticks.
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_rectangle(cr, px, py, pw, ph);
  cairo_fill(cr);
  cairo_set_line_width(cr, 0.5);
  const double sx = nice_step(rx.hi - rx.lo, std::max(2, static_cast<int>(pw / 80)));
  const double sy = nice_step(ry.hi - ry.lo, std::max(2, static_cast<int>(ph / 50)));
  for (double v = std::ceil(rx.lo / sx) * sx; v <= rx.hi + 1e-9 * sx; v += sx) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, X(v), py), cairo_line_to(cr, X(v), py + ph), cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    text(cr, X(v), py + ph + 4, tick_label(v, sx), 10, 0.5, 0);
  }
  for (double v = std::ceil(ry.lo / sy) * sy; v <= ry.hi + 1e-9 * sy; v += sy) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, px, Y(v)), cairo_line_to(cr, px + pw, Y(v)), cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    text(cr, px - 4, Y(v), tick_label(v, sy), 10, 1, 0.5);
  }

  cairo_save(cr);
  cairo_rectangle(cr, px, py, pw, ph);
  cairo_clip(cr);
  const double scale = pw / (rx.hi - rx.lo);
  int top_layer = 0;
  for (const auto& p : c.polygons) top_layer = std::max(top_layer, p.layer);
  for (const auto& k : c.circles) top_layer = std::max(top_layer, k.layer);
  for (int layer = 0; layer <= top_layer; ++layer) {
    for (const auto& p : c.polygons) {
      if (p.points.empty() || p.layer != layer) continue;
      cairo_move_to(cr, X(p.points[0].x), Y(p.points[0].y));
      for (const auto& q : p.points) cairo_line_to(cr, X(q.x), Y(q.y));
      cairo_close_path(cr);
      set_color(cr, p.fill);
      cairo_fill_preserve(cr);
      set_color(cr, p.stroke);
      cairo_set_line_width(cr, 1);
      cairo_stroke(cr);
    }
    for (const auto& k : c.circles) {
      if (k.layer != layer) continue;
      cairo_new_sub_path(cr);
      cairo_arc(cr, X(k.centre.x), Y(k.centre.y), k.r * scale, 0, 2 * M_PI);
      set_color(cr, k.fill);
      cairo_fill_preserve(cr);
      set_color(cr, k.stroke);
      cairo_set_line_width(cr, 1);
      cairo_stroke(cr);
    }
  }
  for (const auto& s : c.series) {
    set_color(cr, s.color);
    cairo_set_line_width(cr, s.width);
    const double dash[] = {6, 4};
    cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
    bool pen = false;
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        pen = false;
        continue;
      }
      if (pen)
        cairo_line_to(cr, X(s.x[i]), Y(s.y[i]));
      else
        cairo_move_to(cr, X(s.x[i]), Y(s.y[i]));
      pen = true;
    }
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    if (s.markers) {
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        cairo_new_sub_path(cr);
        cairo_arc(cr, X(s.x[i]), Y(s.y[i]), 2.5, 0, 2 * M_PI);
        cairo_fill(cr);
      }
    }
  }
  cairo_restore(cr);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, px, py, pw, ph);
  cairo_stroke(cr);

  // Labels and legend.
  cairo_set_source_rgb(cr, 0, 0, 0);
  if (!c.title.empty()) text(cr, x0 + w / 2, y0 + 8, c.title, 13, 0.5, 0, true);
  if (!c.xlabel.empty()) text(cr, px + pw / 2, py + ph + 22, c.xlabel, 11, 0.5, 0);
  if (!c.ylabel.empty()) text(cr, x0 + 12, py + ph / 2, c.ylabel, 11, 0.5, 0.5, false, true);
  double ly = py + 8;
  for (const auto& s : c.series) {
    if (s.label.empty()) continue;
    set_color(cr, s.color);
    cairo_set_line_width(cr, 2.5);
    cairo_move_to(cr, px + pw - 130, ly + 5), cairo_line_to(cr, px + pw - 110, ly + 5),
        cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, px + pw - 104, ly + 5, s.label, 10, 0, 0.5);
    ly += 15;
  }
}

}  // namespace

Rgba palette(std::size_t i) {
  static const Rgba colors[] = {{0.00, 0.45, 0.70, 1}, {0.84, 0.37, 0.00, 1}, {0.00, 0.62, 0.45, 1},
                                {0.80, 0.47, 0.65, 1}, {0.34, 0.71, 0.91, 1}, {0.90, 0.62, 0.00, 1},
                                {0.00, 0.00, 0.00, 1}};
  return colors[i % 7];
}

Result<bool> save(const std::string& path, const std::vector<Chart>& charts, int columns,
                  double cell_w, double cell_h) {
  using R = Result<bool>;
  const bool svg = path.ends_with(".svg"), png = path.ends_with(".png");
  if (!svg && !png) return R::fail(fmt::format("plot file '{}' must end in .svg or .png", path));
  columns = std::max(1, columns);
  const int rows = std::max<int>(1, (static_cast<int>(charts.size()) + columns - 1) / columns);
  const double W = cell_w * columns, H = cell_h * rows;
  cairo_surface_t* surface =
      svg ? cairo_svg_surface_create(path.c_str(), W, H)
          : cairo_image_surface_create(CAIRO_FORMAT_ARGB32, static_cast<int>(W),
                                       static_cast<int>(H));
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(surface);
    return R::fail(fmt::format("cannot create '{}'", path));
  }
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
  cairo_paint(cr);
  for (std::size_t i = 0; i < charts.size(); ++i) {
    draw_chart(cr, charts[i], cell_w * (i % columns), cell_h * (i / columns), cell_w, cell_h);
  }
  cairo_destroy(cr);
  cairo_status_t status = CAIRO_STATUS_SUCCESS;
  if (png) status = cairo_surface_write_to_png(surface, path.c_str());
  cairo_surface_finish(surface);
  if (status == CAIRO_STATUS_SUCCESS) status = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS)
    return R::fail(fmt::format("writing '{}' failed: {}", path, cairo_status_to_string(status)));
  return R::ok(true);
}

Result<std::string> render_png(const std::vector<Chart>& charts, int columns, double cell_w,
                               double cell_h) {
  using R = Result<std::string>;
  columns = std::max(1, columns);
  const int rows = std::max<int>(1, (static_cast<int>(charts.size()) + columns - 1) / columns);
  cairo_surface_t* surface = cairo_image_surface_create(
      CAIRO_FORMAT_ARGB32, static_cast<int>(cell_w * columns), static_cast<int>(cell_h * rows));
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
  cairo_paint(cr);
  for (std::size_t i = 0; i < charts.size(); ++i)
    draw_chart(cr, charts[i], cell_w * (i % columns), cell_h * (i / columns), cell_w, cell_h);
  cairo_destroy(cr);
  std::string png;
  const auto sink = [](void* closure, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
  };
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface, sink, &png);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS)
    return R::fail(std::string("PNG encoding failed: ") + cairo_status_to_string(status));
  return R::ok(std::move(png));
}

}  // namespace mecanum::plot
