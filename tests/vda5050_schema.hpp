#pragma once
// Schema checks of the messages a VDA 5050 vehicle publishes, derived by hand
// from reading the specification's JSON schemas (VDA5050/VDA5050,
// json_schemas/ on release/2.1.0 and main for 3.0): required fields, types,
// enumerations and nesting of connection, state, visualization and factsheet.
// Written for this project (the official files are not available in CI); a
// failing check names the path, so a message that does not follow the
// schema fails the test that received it. Checked once against the official
// files (session 3, jsonschema Draft 7 outside the project): every message of a
// scripted session of both versions validates there, and ~1000 mutations per
// version of them (each field deleted or given a wrong type) get the same
// verdict here and there (docs/vda5050.md, "Schema check").

#include <memory>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace mecanum::testing::vda_schema {

using nlohmann::json;

struct Node {
  enum class T { kObject, kArray, kString, kInteger, kNumber, kBool, kAny } t = T::kAny;
  std::vector<std::pair<std::string, Node>> props;
  std::vector<std::string> required;
  std::vector<std::string> values;  ///< enum (strings)
  std::shared_ptr<Node> items;
  bool date_time = false;
  std::vector<std::string> forbidden;  ///< keys no value of which validates
};

inline Node str() {
  Node n;
  n.t = Node::T::kString;
  return n;
}
inline Node timestamp() {
  Node n = str();
  n.date_time = true;
  return n;
}
inline Node oneof(std::vector<std::string> v) {
  Node n = str();
  n.values = std::move(v);
  return n;
}
inline Node integer() {
  Node n;
  n.t = Node::T::kInteger;
  return n;
}
inline Node number() {
  Node n;
  n.t = Node::T::kNumber;
  return n;
}
inline Node boolean() {
  Node n;
  n.t = Node::T::kBool;
  return n;
}
inline Node array(Node items) {
  Node n;
  n.t = Node::T::kArray;
  n.items = std::make_shared<Node>(std::move(items));
  return n;
}
inline Node object(std::vector<std::pair<std::string, Node>> props, std::vector<std::string> req) {
  Node n;
  n.t = Node::T::kObject;
  n.props = std::move(props);
  n.required = std::move(req);
  return n;
}

inline void check(const json& j, const Node& n, const std::string& path,
                  std::vector<std::string>& out) {
  auto bad = [&](const std::string& why) {
    out.push_back((path.empty() ? "<root>" : path) + ": " + why);
  };
  switch (n.t) {
    case Node::T::kObject: {
      if (!j.is_object()) return bad("must be an object");
      for (const auto& r : n.required)
        if (!j.contains(r)) bad("missing required '" + r + "'");
      for (const auto& f : n.forbidden)
        if (j.contains(f)) bad("'" + f + "' cannot validate in this version");
      for (const auto& [k, sub] : n.props)
        if (j.contains(k)) check(j[k], sub, path.empty() ? k : path + "." + k, out);
      return;
    }
    case Node::T::kArray:
      if (!j.is_array()) return bad("must be an array");
      for (std::size_t i = 0; i < j.size(); ++i)
        check(j[i], *n.items, path + "[" + std::to_string(i) + "]", out);
      return;
    case Node::T::kString:
      if (!j.is_string()) return bad("must be a string");
      if (!n.values.empty() &&
          std::find(n.values.begin(), n.values.end(), j.get<std::string>()) == n.values.end())
        bad("'" + j.get<std::string>() + "' is not one of the enumeration");
      if (n.date_time) {
        static const std::regex iso(
            R"(^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}(\.\d+)?(Z|[+-]\d{2}:\d{2})$)");
        if (!std::regex_match(j.get<std::string>(), iso)) bad("not an ISO 8601 date-time");
      }
      return;
    case Node::T::kInteger:
      if (!j.is_number_integer()) bad("must be an integer");
      return;
    case Node::T::kNumber:
      if (!j.is_number()) bad("must be a number");
      return;
    case Node::T::kBool:
      if (!j.is_boolean()) bad("must be a boolean");
      return;
    case Node::T::kAny:
      return;
  }
}

inline std::vector<std::pair<std::string, Node>> header_props() {
  return {{"headerId", integer()},
          {"timestamp", timestamp()},
          {"version", str()},
          {"manufacturer", str()},
          {"serialNumber", str()}};
}
inline std::vector<std::string> header_req() {
  return {"headerId", "timestamp", "version", "manufacturer", "serialNumber"};
}
inline std::vector<std::pair<std::string, Node>> with_header(
    std::vector<std::pair<std::string, Node>> p) {
  auto h = header_props();
  h.insert(h.end(), p.begin(), p.end());
  return h;
}
inline std::vector<std::string> with_req(std::vector<std::string> r) {
  auto h = header_req();
  h.insert(h.end(), r.begin(), r.end());
  return h;
}

inline Node connection(bool v3) {
  return object(
      with_header(
          {{"connectionState",
            oneof(v3 ? std::vector<std::string>{"ONLINE", "OFFLINE", "HIBERNATING",
                                                "CONNECTION_BROKEN"}
                     : std::vector<std::string>{"ONLINE", "OFFLINE", "CONNECTIONBROKEN"})}}),
      with_req({"connectionState"}));
}

inline Node position(bool v3) {
  return object({{"x", number()},
                 {"y", number()},
                 {"theta", number()},
                 {"mapId", str()},
                 {v3 ? "localized" : "positionInitialized", boolean()},
                 {"localizationScore", number()},
                 {"deviationRange", number()}},
                {"x", "y", "theta", "mapId", v3 ? "localized" : "positionInitialized"});
}
inline Node velocity() {
  return object({{"vx", number()}, {"vy", number()}, {"omega", number()}}, {});
}

inline Node action_state(bool v3) {
  const std::vector<std::string> s2{"WAITING", "INITIALIZING", "RUNNING", "FINISHED", "FAILED"};
  const std::vector<std::string> s3{"WAITING",   "INITIALIZING", "RUNNING", "PAUSED",
                                    "RETRIABLE", "FINISHED",     "FAILED"};
  return object({{"actionId", str()},
                 {"actionType", str()},
                 {"actionStatus", oneof(v3 ? s3 : s2)},
                 {v3 ? "actionResult" : "resultDescription", str()}},
                {"actionId", "actionStatus"});
}

inline Node state(bool v3) {
  const Node ref = object({{"referenceKey", str()}, {"referenceValue", str()}},
                          {"referenceKey", "referenceValue"});
  const Node error = object(
      {{"errorType", str()},
       {"errorReferences", array(ref)},
       {"errorDescription", str()},
       {"errorHint", str()},
       {"errorLevel", oneof(v3 ? std::vector<std::string>{"WARNING", "URGENT", "CRITICAL", "FATAL"}
                               : std::vector<std::string>{"WARNING", "FATAL"})}},
      {"errorType", "errorLevel"});
  const Node node_pos =
      object({{"x", number()}, {"y", number()}, {"theta", number()}, {"mapId", str()}},
             {"x", "y", "mapId"});
  const Node node_state = object({{"nodeId", str()},
                                  {"sequenceId", integer()},
                                  {"released", boolean()},
                                  {"nodePosition", node_pos}},
                                 {"nodeId", "sequenceId", "released"});
  const Node edge_state =
      object({{"edgeId", str()}, {"sequenceId", integer()}, {"released", boolean()}},
             {"edgeId", "sequenceId", "released"});
  std::vector<std::pair<std::string, Node>> p{{"orderId", str()},
                                              {"orderUpdateId", integer()},
                                              {"lastNodeId", str()},
                                              {"lastNodeSequenceId", integer()},
                                              {"nodeStates", array(node_state)},
                                              {"edgeStates", array(edge_state)},
                                              {"driving", boolean()},
                                              {"paused", boolean()},
                                              {"newBaseRequest", boolean()},
                                              {"distanceSinceLastNode", number()},
                                              {"actionStates", array(action_state(v3))},
                                              {"errors", array(error)},
                                              {"velocity", velocity()}};
  std::vector<std::string> r{"orderId",       "orderUpdateId", "lastNodeId", "lastNodeSequenceId",
                             "nodeStates",    "edgeStates",    "driving",    "actionStates",
                             "operatingMode", "errors",        "safetyState"};
  if (v3) {
    p.push_back({"instantActionStates", array(action_state(true))});
    p.push_back({"powerSupply", object({{"stateOfCharge", number()}, {"charging", boolean()}},
                                       {"stateOfCharge", "charging"})});
    p.push_back({"operatingMode", oneof({"STARTUP", "AUTOMATIC", "SEMIAUTOMATIC", "INTERVENED",
                                         "MANUAL", "SERVICE", "TEACH_IN"})});
    p.push_back(
        {"safetyState", object({{"activeEmergencyStop", oneof({"MANUAL", "REMOTE", "NONE"})},
                                {"fieldViolation", boolean()}},
                               {"activeEmergencyStop", "fieldViolation"})});
    p.push_back({"mobileRobotPosition", position(true)});
    r.push_back("instantActionStates");
    r.push_back("powerSupply");
  } else {
    p.push_back({"batteryState", object({{"batteryCharge", number()}, {"charging", boolean()}},
                                        {"batteryCharge", "charging"})});
    p.push_back(
        {"operatingMode", oneof({"AUTOMATIC", "SEMIAUTOMATIC", "MANUAL", "SERVICE", "TEACHIN"})});
    p.push_back({"safetyState", object({{"eStop", oneof({"AUTOACK", "MANUAL", "REMOTE", "NONE"})},
                                        {"fieldViolation", boolean()}},
                                       {"eStop", "fieldViolation"})});
    p.push_back({"agvPosition", position(false)});
    r.push_back("batteryState");
  }
  return object(with_header(p), with_req(r));
}

inline Node visualization(bool v3) {
  std::vector<std::pair<std::string, Node>> p{
      {v3 ? "mobileRobotPosition" : "agvPosition", position(v3)}, {"velocity", velocity()}};
  if (v3) p.push_back({"referenceStateHeaderId", integer()});
  // 2.1 requires nothing at all; 3.0 the header and the state it refers to.
  return object(with_header(p),
                v3 ? with_req({"referenceStateHeaderId"}) : std::vector<std::string>{});
}

inline Node factsheet(bool v3) {
  const Node scopes = array(oneof(v3 ? std::vector<std::string>{"INSTANT", "NODE", "EDGE", "ZONE"}
                                     : std::vector<std::string>{"INSTANT", "NODE", "EDGE"}));
  std::vector<std::string> action_req{"actionType", "actionScopes"};
  if (v3) {
    action_req.push_back("pauseAllowed");
    action_req.push_back("cancelAllowed");
  }
  Node action = object({{"actionType", str()},
                        {"actionDescription", str()},
                        {"actionScopes", scopes},
                        {"pauseAllowed", boolean()},
                        {"cancelAllowed", boolean()}},
                       action_req);
  if (v3)
    action.props.push_back({"blockingTypes", array(oneof({"NONE", "SOFT", "SINGLE", "HARD"}))});
  // The optional limits the vehicle publishes: integers (lengths) and numbers (intervals).
  const auto integers = [](std::vector<std::string> keys) {
    std::vector<std::pair<std::string, Node>> p;
    for (auto& k : keys) p.push_back({std::move(k), integer()});
    return object(p, {});
  };
  const std::vector<std::string> arrays{"order.nodes",  "order.edges",      "node.actions",
                                        "edge.actions", "instantActions",   "state.actionStates",
                                        "state.errors", "state.nodeStates", "state.edgeStates"};
  // 2.1 declares blockingTypes "type: array" with a string enum: no value can validate, so a
  // vehicle must leave the optional field out.
  if (!v3) action.forbidden.push_back("blockingTypes");
  std::vector<std::pair<std::string, Node>> p;
  std::vector<std::string> r;
  if (v3) {
    p = {{"typeSpecification", object({{"seriesName", str()},
                                       {"seriesDescription", str()},
                                       {"mobileRobotKinematics", str()},
                                       {"mobileRobotClass", str()},
                                       {"maximumLoadMass", number()},
                                       {"localizationTypes", array(str())},
                                       {"navigationTypes", array(str())}},
                                      {"seriesName", "mobileRobotKinematics", "mobileRobotClass",
                                       "maximumLoadMass", "localizationTypes", "navigationTypes"})},
         {"physicalParameters",
          object({{"minimumSpeed", number()},
                  {"maximumSpeed", number()},
                  {"maximumAngularSpeed", number()},
                  {"maximumAcceleration", number()},
                  {"maximumDeceleration", number()},
                  {"minimumHeight", number()},
                  {"maximumHeight", number()},
                  {"width", number()},
                  {"length", number()}},
                 {"minimumSpeed", "maximumSpeed", "maximumAcceleration", "maximumDeceleration",
                  "minimumHeight", "maximumHeight", "width", "length"})},
         {"protocolLimits",
          object({{"maximumStringLengths", integers({"maximumMessageLength", "maximumIdLength"})},
                  {"maximumArrayLengths", integers(arrays)},
                  {"timing", object({{"minimumOrderInterval", number()},
                                     {"minimumStateInterval", number()},
                                     {"defaultStateInterval", number()},
                                     {"visualizationInterval", number()}},
                                    {"minimumOrderInterval", "minimumStateInterval"})}},
                 {"maximumStringLengths", "maximumArrayLengths", "timing"})},
         {"protocolFeatures",
          object({{"optionalParameters", array(object({}, {"parameter", "support"}))},
                  {"mobileRobotActions", array(action)}},
                 {"optionalParameters", "mobileRobotActions"})},
         {"mobileRobotGeometry", object({}, {})},
         {"loadSpecification", object({}, {})}};
    r = with_req({"typeSpecification", "physicalParameters", "protocolLimits", "protocolFeatures",
                  "mobileRobotGeometry", "loadSpecification"});
  } else {
    p = {{"typeSpecification",
          object({{"seriesName", str()},
                  {"seriesDescription", str()},
                  {"agvKinematic", oneof({"DIFF", "OMNI", "THREEWHEEL"})},
                  {"agvClass", oneof({"FORKLIFT", "CONVEYOR", "TUGGER", "CARRIER"})},
                  {"maxLoadMass", number()},
                  {"localizationTypes",
                   array(oneof({"NATURAL", "REFLECTOR", "RFID", "DMC", "SPOT", "GRID"}))},
                  {"navigationTypes",
                   array(oneof({"PHYSICAL_LINE_GUIDED", "VIRTUAL_LINE_GUIDED", "AUTONOMOUS"}))}},
                 {"seriesName", "agvKinematic", "agvClass", "maxLoadMass", "localizationTypes",
                  "navigationTypes"})},
         {"physicalParameters", object({{"speedMin", number()},
                                        {"speedMax", number()},
                                        {"accelerationMax", number()},
                                        {"decelerationMax", number()},
                                        {"heightMax", number()},
                                        {"width", number()},
                                        {"length", number()}},
                                       {"speedMin", "speedMax", "accelerationMax",
                                        "decelerationMax", "heightMax", "width", "length"})},
         {"protocolLimits", object({{"maxStringLens", integers({"msgLen", "idLen"})},
                                    {"maxArrayLens", integers(arrays)},
                                    {"timing", object({{"minOrderInterval", number()},
                                                       {"minStateInterval", number()},
                                                       {"defaultStateInterval", number()},
                                                       {"visualizationInterval", number()}},
                                                      {"minOrderInterval", "minStateInterval"})}},
                                   {"maxStringLens", "maxArrayLens", "timing"})},
         {"protocolFeatures",
          object({{"optionalParameters", array(object({}, {"parameter", "support"}))},
                  {"agvActions", array(action)}},
                 {"optionalParameters", "agvActions"})},
         {"agvGeometry", object({}, {})},
         {"loadSpecification", object({}, {})}};
    // 2.1's factsheet does not require headerId/timestamp, only the identification.
    r = {"version",           "manufacturer",       "serialNumber",
         "typeSpecification", "physicalParameters", "protocolLimits",
         "protocolFeatures",  "agvGeometry",        "loadSpecification"};
  }
  return object(with_header(p), r);
}

/// Problems of a message published on `leaf` (connection, state, visualization, factsheet); empty
/// when valid.
inline std::vector<std::string> validate(const std::string& leaf, const json& j, bool v3) {
  std::vector<std::string> out;
  if (leaf == "connection")
    check(j, connection(v3), "", out);
  else if (leaf == "state")
    check(j, state(v3), "", out);
  else if (leaf == "visualization")
    check(j, visualization(v3), "", out);
  else if (leaf == "factsheet")
    check(j, factsheet(v3), "", out);
  else
    out.push_back("unknown topic " + leaf);
  return out;
}

}  // namespace mecanum::testing::vda_schema
