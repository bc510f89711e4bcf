#pragma once
// Incoming VDA 5050 messages (order, instantActions): parsed and checked
// before anything reaches the engine. Every check is bounded (sizes limited
// first) and every failure is a typed VDA 5050 error with references, never
// an exception. Units stay the protocol's here (metres); the adapter converts.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/expected.hpp"
#include "vda5050/protocol.hpp"

namespace mecanum::vda5050 {

/// Bounds published in the factsheet (protocolLimits) and enforced here.
struct Limits {
  std::size_t max_message = 64 * 1024;  ///< bytes
  std::size_t max_nodes = 64, max_edges = 63;
  std::size_t max_instant_actions = 16;
  std::size_t max_id = 128;  ///< characters of an id
};

struct VdaError {
  std::string type;
  std::string level = "WARNING";
  std::string description;
  std::vector<std::pair<std::string, std::string>> references;  ///< referenceKey, referenceValue
};

struct OrderNode {
  std::string id;
  std::int64_t sequence = 0;
  bool released = false;
  bool has_position = false;
  double x = 0, y = 0;  ///< m on the map
  std::optional<double> theta;
  std::optional<double> deviation_xy;     ///< m (3.0: the ellipse's smaller half axis)
  std::optional<double> deviation_theta;  ///< rad
  std::string map_id;
};

struct OrderEdge {
  std::string id;
  std::int64_t sequence = 0;
  bool released = false;
  std::string start, end;           ///< node ids (2.1: required; 3.0: implied by the sequence)
  std::optional<double> max_speed;  ///< m/s (2.1 maxSpeed, 3.0 maximumSpeed), > 0
};

struct Order {
  std::int64_t header_id = 0;
  std::string order_id;
  std::int64_t update_id = 0;
  std::vector<OrderNode> nodes;  ///< sorted by sequenceId
  std::vector<OrderEdge> edges;  ///< sorted by sequenceId
  /// Nodes and edges with released = true (the base) come first, then the horizon.
  std::size_t base_nodes = 0, base_edges = 0;
};

struct InstantAction {
  std::string id, type;
};

/// Parses and checks an order: schema (required fields, types, enums), the
/// header (manufacturer, serial number), the graph (node and edge sequence ids
/// alternate even/odd and increase by one, edges connect the nodes around
/// them, the base is a prefix, at least one node), positions on `map_id`,
/// and node/edge actions (none are supported: each is an error, not ignored).
/// Edges: maxSpeed (3.0: maximumSpeed) is kept; what the vehicle cannot honour
/// is rejected: a fixed orientation on the edge, rotationAllowed = false (2.1;
/// the heading turns along the whole way between nodes) and maxRotationSpeed.
Expected<Order, VdaError> parse_order(const std::string& payload, Version v,
                                      const std::string& manufacturer, const std::string& serial,
                                      const std::string& map_id, const Limits& limits = {});

/// Parses the actions of an instantActions message (their types are judged by the adapter).
Expected<std::vector<InstantAction>, VdaError> parse_instant_actions(
    const std::string& payload, Version v, const std::string& manufacturer,
    const std::string& serial, const Limits& limits = {});

}  // namespace mecanum::vda5050
