#pragma once
// Incremental 2-D k-d tree for nearest-neighbour and radius queries in
// sampling planners (O(log n) expected per query on random insertions, which
// keeps RRT fast at 10^5 nodes where a linear scan would not).

#include <cstdint>
#include <vector>

#include "core/vec2.hpp"

namespace mecanum {

class KdTree2 {
 public:
  void reserve(std::size_t n) { nodes_.reserve(n); }
  /// Removes every point, keeping the storage.
  void clear() { nodes_.clear(); }
  /// Adds p; returns its index (0, 1, 2, ... in insertion order).
  std::size_t insert(Vec2 p);
  /// Index of the point closest to q (ties: any). The tree must not be empty.
  [[nodiscard]] std::size_t nearest(Vec2 q) const;
  /// Indices of all points within distance r of q (appended to out).
  void within(Vec2 q, double r, std::vector<std::size_t>& out) const;
  [[nodiscard]] Vec2 point(std::size_t i) const { return nodes_[i].p; }
  [[nodiscard]] std::size_t size() const { return nodes_.size(); }
  [[nodiscard]] bool empty() const { return nodes_.empty(); }

 private:
  static constexpr std::size_t kLinearScan = 96;  ///< below this size nearest() scans
  struct Node {
    Vec2 p;
    std::int32_t child[2] = {-1, -1};
    std::uint8_t axis = 0;
  };
  std::vector<Node> nodes_;
};

}  // namespace mecanum
