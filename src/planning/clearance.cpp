#include "planning/clearance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace mecanum {
namespace {

constexpr double kTiny = 1e-6;  ///< mm: clearance differences below this are rounding

/// The point of least clearance on segment ab, to within 1/64 of its length
/// (the value itself is exact from vehicle_clearance(a, b)).
Vec2 least_clearance_point(const ConfigurationSpace& cs, Vec2 a, Vec2 b) {
  Vec2 best = a;
  double c = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= 64; ++k) {
    const Vec2 p = a + (b - a) * (k / 64.0);
    if (const double v = cs.vehicle_clearance(p); v < c) c = v, best = p;
  }
  return best;
}

}  // namespace

std::vector<double> path_segment_clearance(const ConfigurationSpace& cs,
                                           const std::vector<Vec2>& path) {
  std::vector<double> out;
  for (std::size_t i = 1; i < path.size(); ++i)
    out.push_back(cs.vehicle_clearance(path[i - 1], path[i]));
  return out;
}

void annotate_clearance(const ConfigurationSpace& cs, double allowance, PlanResult& r) {
  if (r.path.size() < 2) return;
  r.segment_clearance.clear();  // in place: a reused result keeps its storage
  for (std::size_t i = 1; i < r.path.size(); ++i)
    r.segment_clearance.push_back(cs.vehicle_clearance(r.path[i - 1], r.path[i]));
  r.min_clearance = *std::min_element(r.segment_clearance.begin(), r.segment_clearance.end());
  r.narrow.clear();
  const double margin = r.margin;
  for (std::size_t i = 0; i < r.segment_clearance.size();) {
    if (r.segment_clearance[i] >= margin - kTiny) {
      ++i;
      continue;
    }
    NarrowPlace n{i, i, {}, r.segment_clearance[i]};
    std::size_t least = i;
    for (; i < r.segment_clearance.size() && r.segment_clearance[i] < margin - kTiny; ++i) {
      n.last_segment = i;
      if (r.segment_clearance[i] < n.clearance) n.clearance = r.segment_clearance[i], least = i;
    }
    n.where = least_clearance_point(cs, r.path[least], r.path[least + 1]);
    r.narrow.push_back(n);
  }
  if (margin <= 0)
    r.warnings.push_back(
        "safety_margin is 0: the path may pass obstacles at any small distance, while the "
        "vehicle's tracking error reaches 13 mm at 200 mm/s");
  if (r.margin_reduced) {
    std::string where;
    for (std::size_t k = 0; k < r.narrow.size() && k < 5; ++k)
      where += fmt::format("{}({:.0f}, {:.0f}) with {:.1f} mm", k ? ", " : "", r.narrow[k].where.x,
                           r.narrow[k].where.y, r.narrow[k].clearance);
    r.warnings.push_back(fmt::format(
        "no path keeps the {:.1f} mm safety margin: planned with {:.1f} mm and centred in the "
        "narrow part; clearance below the margin at {}",
        margin, r.margin_used, where.empty() ? "no point" : where));
  }
  if (r.ok() && r.min_clearance < allowance) {
    const auto k = static_cast<std::size_t>(
        std::min_element(r.segment_clearance.begin(), r.segment_clearance.end()) -
        r.segment_clearance.begin());
    const Vec2 worst = least_clearance_point(cs, r.path[k], r.path[k + 1]);
    r.status = PlanStatus::kTooNarrow;
    r.message = fmt::format(
        "the path leaves the vehicle {:.1f} mm clearance at ({:.0f}, {:.0f}), less than the "
        "{:.1f} mm its tracking error needs: not safe to drive",
        r.min_clearance, worst.x, worst.y, allowance);
  }
}

std::vector<double> segment_speed_caps(const PlanResult& r, double cruise, double full,
                                       double floor_speed) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(cruise) || !positive(full) || !positive(floor_speed)) return {};
  std::vector<double> caps;
  caps.reserve(r.segment_clearance.size());
  for (const double c : r.segment_clearance) {
    const double scaled = c >= full ? cruise : std::max(floor_speed, cruise * c / full);
    caps.push_back(std::min(cruise, scaled));
  }
  return caps;
}

double safe_blend_tolerance(const PlanResult& r, double requested, double allowance) {
  const auto& sc = r.segment_clearance;
  if (sc.size() < 2) return requested;
  double limit = std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k < sc.size(); ++k)
    limit = std::min(limit, std::min(sc[k - 1], sc[k]) - allowance);
  limit = std::max(limit, 0.5);
  return requested > 0 ? std::min(requested, limit) : limit;
}

}  // namespace mecanum
