#include "vda5050/order.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace mecanum::vda5050 {
namespace {

using nlohmann::json;

/// A validation failure while walking a message: where and why.
struct Bad {
  std::string path, why;
};

class Reader {
 public:
  Reader(const json& j, std::string path) : j_(j), path_(std::move(path)) {}
  [[nodiscard]] const json* field(const char* k, bool required, json::value_t t1,
                                  json::value_t t2 = json::value_t::discarded) const {
    const auto it = j_.find(k);
    if (it == j_.end()) {
      if (required) throw Bad{at(k), "is required"};
      return nullptr;
    }
    const auto t = it->type();
    // JSON integers arrive as signed or unsigned; both are "integer" and "number".
    const auto norm = [](json::value_t x) {
      return x == json::value_t::number_unsigned ? json::value_t::number_integer : x;
    };
    const bool number_ok = t1 == json::value_t::number_float && it->is_number();
    if (!number_ok && norm(t) != norm(t1) && norm(t) != norm(t2))
      throw Bad{at(k), fmt::format("must be {}", name(t1))};
    if (it->is_number_float() && !std::isfinite(it->get<double>()))
      throw Bad{at(k), "must be finite"};
    return &*it;
  }
  [[nodiscard]] std::string str(const char* k, std::size_t max_len, bool required = true) const {
    const json* f = field(k, required, json::value_t::string);
    if (!f) return {};
    const auto& s = f->get_ref<const std::string&>();
    if (s.size() > max_len) throw Bad{at(k), fmt::format("longer than {} characters", max_len)};
    return s;
  }
  [[nodiscard]] std::int64_t integer(const char* k) const {
    const json* f = field(k, true, json::value_t::number_integer);
    if (f->is_number_unsigned() && f->get<std::uint64_t>() > 0x7fffffffffffffffULL)
      throw Bad{at(k), "too large"};
    const auto v = f->get<std::int64_t>();
    if (v < 0) throw Bad{at(k), "must not be negative"};
    return v;
  }
  [[nodiscard]] std::optional<double> number(const char* k) const {
    const json* f = field(k, false, json::value_t::number_float);
    return f ? std::optional<double>(f->get<double>()) : std::nullopt;
  }
  [[nodiscard]] bool boolean(const char* k) const {
    return field(k, true, json::value_t::boolean)->get<bool>();
  }
  [[nodiscard]] const json& array(const char* k, std::size_t max, bool required = true) const {
    static const json empty = json::array();
    const json* f = field(k, required, json::value_t::array);
    if (!f) return empty;
    if (f->size() > max) throw Bad{at(k), fmt::format("more than {} entries", max)};
    return *f;
  }
  [[nodiscard]] std::string at(const char* k) const { return path_.empty() ? k : path_ + "." + k; }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  static const char* name(json::value_t t) {
    switch (t) {
      case json::value_t::string:
        return "a string";
      case json::value_t::boolean:
        return "a boolean";
      case json::value_t::array:
        return "an array";
      case json::value_t::object:
        return "an object";
      case json::value_t::number_integer:
        return "an integer";
      default:
        return "a number";
    }
  }
  const json& j_;
  std::string path_;
};

Reader object_at(const json& j, const std::string& path) {
  if (!j.is_object()) throw Bad{path, "must be an object"};
  return Reader(j, path);
}

/// The header every message shares; the message must be meant for us.
std::int64_t check_header(const Reader& r, Version v, const std::string& manufacturer,
                          const std::string& serial, const Limits& lim) {
  const auto header = r.integer("headerId");
  (void)r.str("timestamp", 64);
  const std::string version = r.str("version", 32);
  const std::string major = vocabulary(v).version;
  if (version.substr(0, 2) != major.substr(0, 2))
    throw Bad{"version", fmt::format("'{}' is not protocol version {}.x", version, major[0])};
  if (r.str("manufacturer", lim.max_id) != manufacturer)
    throw Bad{"manufacturer", "is not this vehicle's"};
  if (r.str("serialNumber", lim.max_id) != serial)
    throw Bad{"serialNumber", "is not this vehicle's"};
  return header;
}

std::optional<json> parse_json(const std::string& payload, const Limits& lim, VdaError& err,
                               Version v) {
  const auto& w = vocabulary(v);
  if (payload.size() > lim.max_message) {
    err = {w.validation,
           "WARNING",
           fmt::format("message of {} bytes exceeds {} bytes", payload.size(), lim.max_message),
           {}};
    return std::nullopt;
  }
  // Depth is bounded by the size; nlohmann's parser does not throw with allow_exceptions=false.
  json j = json::parse(payload, nullptr, false);
  if (j.is_discarded()) {
    err = {w.validation, "WARNING", "not valid JSON", {}};
    return std::nullopt;
  }
  return j;
}

void check_actions(const Reader& r, const char* what, const std::string& id, Version v) {
  const json& actions = r.array("actions", 32);
  if (actions.empty()) return;
  // Node and edge actions: none are supported (the vehicle carries no load
  // handling); rejecting them is the honest answer, a silent skip is not.
  const json& a = actions.front();
  std::string type = a.is_object() && a.contains("actionType") && a["actionType"].is_string()
                         ? a["actionType"].get<std::string>()
                         : "?";
  throw VdaError{vocabulary(v).unsupported,
                 "WARNING",
                 fmt::format("{} '{}': action '{}' is not supported", what, id, type),
                 {{"actionType", type}, {std::string(what) + "Id", id}}};
}

/// Edge attributes that constrain the heading or its rate between nodes. The
/// trajectory turns the heading smoothly along the whole way from node to node
/// (free navigation), so none of them can be honoured: rejected, not ignored.
void check_edge_motion(const Reader& e, const std::string& id, Version v) {
  // 2.1 has no UNSUPPORTED_PARAMETER; its orderError covers an order the vehicle cannot take.
  const char* type = v == Version::k2_1 ? "orderError" : "UNSUPPORTED_PARAMETER";
  auto reject = [&](const char* key, const std::string& why) {
    throw VdaError{type,
                   "WARNING",
                   fmt::format("edge '{}': {} {}", id, key, why),
                   {{"edgeId", id}, {"field", e.at(key)}}};
  };
  if (e.number("orientation"))
    reject("orientation",
           "is not supported (the heading is free between nodes; give the "
           "heading as the nodes' theta)");
  if (e.number("maxRotationSpeed"))
    reject("maxRotationSpeed", "is not supported (the factsheet's maximum applies)");
  if (v == Version::k2_1) {
    if (const json* f = e.field("rotationAllowed", false, json::value_t::boolean);
        f && !f->get<bool>())
      reject("rotationAllowed", "= false is not supported (the vehicle turns on the edge)");
  }
}

}  // namespace

Expected<Order, VdaError> parse_order(const std::string& payload, Version v,
                                      const std::string& manufacturer, const std::string& serial,
                                      const std::string& map_id, const Limits& lim) {
  const auto& w = vocabulary(v);
  VdaError err;
  const auto j = parse_json(payload, lim, err, v);
  if (!j) return Unexpected{err};
  Order o;
  try {
    const Reader r = object_at(*j, "");
    o.header_id = check_header(r, v, manufacturer, serial, lim);
    o.order_id = r.str("orderId", lim.max_id);
    o.update_id = r.integer("orderUpdateId");
    const json& nodes = r.array("nodes", lim.max_nodes);
    const json& edges = r.array("edges", lim.max_edges);
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const Reader n = object_at(nodes[i], fmt::format("nodes[{}]", i));
      OrderNode node;
      node.id = n.str("nodeId", lim.max_id);
      node.sequence = n.integer("sequenceId");
      node.released = n.boolean("released");
      if (const json* p = n.field("nodePosition", false, json::value_t::object)) {
        const Reader pr(*p, n.at("nodePosition"));
        node.has_position = true;
        node.x = pr.field("x", true, json::value_t::number_float)->get<double>();
        node.y = pr.field("y", true, json::value_t::number_float)->get<double>();
        node.theta = pr.number("theta");
        node.map_id = pr.str("mapId", lim.max_id);
        if (v == Version::k2_1) {
          node.deviation_xy = pr.number("allowedDeviationXY");
        } else if (const json* e = pr.field("allowedDeviationXY", false, json::value_t::object)) {
          const Reader er(*e, pr.at("allowedDeviationXY"));
          const double a = er.field("a", true, json::value_t::number_float)->get<double>();
          const double b = er.field("b", true, json::value_t::number_float)->get<double>();
          (void)er.field("theta", true, json::value_t::number_float);
          node.deviation_xy = std::min(a, b);  // the circle inside the ellipse
        }
        node.deviation_theta = pr.number("allowedDeviationTheta");
        if (node.deviation_xy && *node.deviation_xy < 0)
          throw Bad{pr.at("allowedDeviationXY"), "must not be negative"};
        if (node.deviation_theta && *node.deviation_theta < 0)
          throw Bad{pr.at("allowedDeviationTheta"), "must not be negative"};
      }
      check_actions(n, "node", node.id, v);
      o.nodes.push_back(std::move(node));
    }
    for (std::size_t i = 0; i < edges.size(); ++i) {
      const Reader e = object_at(edges[i], fmt::format("edges[{}]", i));
      OrderEdge edge;
      edge.id = e.str("edgeId", lim.max_id);
      edge.sequence = e.integer("sequenceId");
      edge.released = e.boolean("released");
      edge.start = e.str("startNodeId", lim.max_id, v == Version::k2_1);
      edge.end = e.str("endNodeId", lim.max_id, v == Version::k2_1);
      edge.max_speed = e.number(v == Version::k2_1 ? "maxSpeed" : "maximumSpeed");
      if (edge.max_speed && *edge.max_speed <= 0)
        throw Bad{e.at(v == Version::k2_1 ? "maxSpeed" : "maximumSpeed"), "must be positive"};
      check_edge_motion(e, edge.id, v);
      check_actions(e, "edge", edge.id, v);
      o.edges.push_back(std::move(edge));
    }
  } catch (const Bad& b) {
    return Unexpected{VdaError{
        w.validation, "WARNING", fmt::format("order: {}: {}", b.path, b.why), {{"field", b.path}}}};
  } catch (const VdaError& e) {
    VdaError out = e;
    out.references.insert(out.references.begin(), {"orderId", o.order_id});
    return Unexpected{out};
  }
  // ---- the graph: n0 e1 n2 e3 ... — nodes even, edges odd, each one more.
  auto invalid = [&](std::string why, std::string key = {}, std::string value = {}) {
    VdaError e{w.invalid_order, "WARNING", "order " + o.order_id + ": " + why, {}};
    e.references.push_back({"orderId", o.order_id});
    if (!key.empty()) e.references.push_back({std::move(key), std::move(value)});
    return Unexpected{e};
  };
  if (o.nodes.empty()) return invalid("no nodes");
  if (o.edges.size() + 1 != o.nodes.size())
    return invalid(fmt::format("{} nodes need {} edges, got {}", o.nodes.size(), o.nodes.size() - 1,
                               o.edges.size()));
  std::sort(o.nodes.begin(), o.nodes.end(),
            [](const auto& a, const auto& b) { return a.sequence < b.sequence; });
  std::sort(o.edges.begin(), o.edges.end(),
            [](const auto& a, const auto& b) { return a.sequence < b.sequence; });
  const std::int64_t first = o.nodes.front().sequence;
  if (first % 2 != 0) return invalid("node sequenceIds must be even", "nodeId", o.nodes[0].id);
  for (std::size_t i = 0; i < o.nodes.size(); ++i) {
    const auto& n = o.nodes[i];
    if (n.sequence != first + 2 * static_cast<std::int64_t>(i))
      return invalid(fmt::format("node '{}': sequenceId {} breaks the sequence (expected {})", n.id,
                                 n.sequence, first + 2 * static_cast<std::int64_t>(i)),
                     "nodeId", n.id);
    if (!n.has_position)
      return invalid(fmt::format("node '{}': no nodePosition (free navigation needs it)", n.id),
                     "nodeId", n.id);
    if (n.map_id != map_id)
      return Unexpected{VdaError{w.unknown_map,
                                 "WARNING",
                                 fmt::format("node '{}': mapId '{}' is not the vehicle's map '{}'",
                                             n.id, n.map_id, map_id),
                                 {{"orderId", o.order_id}, {"nodeId", n.id}, {"mapId", n.map_id}}}};
  }
  for (std::size_t i = 0; i < o.edges.size(); ++i) {
    const auto& e = o.edges[i];
    if (e.sequence != first + 1 + 2 * static_cast<std::int64_t>(i))
      return invalid(fmt::format("edge '{}': sequenceId {} breaks the sequence (expected {})", e.id,
                                 e.sequence, first + 1 + 2 * static_cast<std::int64_t>(i)),
                     "edgeId", e.id);
    if ((!e.start.empty() && e.start != o.nodes[i].id) ||
        (!e.end.empty() && e.end != o.nodes[i + 1].id))
      return invalid(fmt::format("edge '{}' ({} -> {}) does not connect '{}' and '{}'", e.id,
                                 e.start, e.end, o.nodes[i].id, o.nodes[i + 1].id),
                     "edgeId", e.id);
  }
  // The base (released) is a prefix of the graph: no released part after the horizon began.
  while (o.base_nodes < o.nodes.size() && o.nodes[o.base_nodes].released) ++o.base_nodes;
  while (o.base_edges < o.edges.size() && o.edges[o.base_edges].released) ++o.base_edges;
  if (o.base_nodes == 0) return invalid("the first node must be released");
  for (std::size_t i = o.base_nodes; i < o.nodes.size(); ++i)
    if (o.nodes[i].released)
      return invalid(fmt::format("node '{}' is released after the horizon began", o.nodes[i].id),
                     "nodeId", o.nodes[i].id);
  for (std::size_t i = o.base_edges; i < o.edges.size(); ++i)
    if (o.edges[i].released)
      return invalid(fmt::format("edge '{}' is released after the horizon began", o.edges[i].id),
                     "edgeId", o.edges[i].id);
  if (o.base_edges + 1 != o.base_nodes)
    return invalid("the base must end with a released node between released edges");
  return o;
}

Expected<std::vector<InstantAction>, VdaError> parse_instant_actions(
    const std::string& payload, Version v, const std::string& manufacturer,
    const std::string& serial, const Limits& lim) {
  const auto& w = vocabulary(v);
  VdaError err;
  const auto j = parse_json(payload, lim, err, v);
  if (!j) return Unexpected{err};
  std::vector<InstantAction> out;
  try {
    const Reader r = object_at(*j, "");
    (void)check_header(r, v, manufacturer, serial, lim);
    const json& actions = r.array("actions", lim.max_instant_actions);
    for (std::size_t i = 0; i < actions.size(); ++i) {
      const Reader a = object_at(actions[i], fmt::format("actions[{}]", i));
      InstantAction ia;
      ia.id = a.str("actionId", lim.max_id);
      ia.type = a.str("actionType", lim.max_id);
      const std::string blocking = a.str("blockingType", 16);
      const bool ok =
          blocking == "NONE" || (v == Version::k2_1 && (blocking == "SOFT" || blocking == "HARD"));
      if (!ok) throw Bad{a.at("blockingType"), "'" + blocking + "' is not allowed here"};
      (void)a.array("actionParameters", 32, false);
      out.push_back(std::move(ia));
    }
  } catch (const Bad& b) {
    return Unexpected{VdaError{w.validation,
                               "WARNING",
                               fmt::format("instantActions: {}: {}", b.path, b.why),
                               {{"field", b.path}}}};
  }
  return out;
}

}  // namespace mecanum::vda5050
