#include "vda5050/adapter.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <utility>

#include <fmt/format.h>

#include "core/angle.hpp"

namespace mecanum::vda5050 {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// ISO 8601 UTC with milliseconds, e.g. 2026-12-14T17:41:12.123Z.
std::string timestamp_now() {
  const auto now = std::chrono::system_clock::now();
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count();
  const std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:03d}Z", buf, static_cast<int>(ms % 1000));
}

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

json references(const std::vector<std::pair<std::string, std::string>>& refs) {
  json a = json::array();
  for (const auto& [k, v] : refs) a.push_back({{"referenceKey", k}, {"referenceValue", v}});
  return a;
}

/// The protective field is violated: the vehicle stopped (or stays stopped) for an obstacle.
bool field_violation(const service::ServiceState& s) {
  return s.safety.mode == service::SafetyMode::kProtectiveStop ||
         s.safety.mode == service::SafetyMode::kBlocked;
}

constexpr std::size_t kMaxActions = 64, kMaxErrors = 16;
/// Engine command answers are bounded by the service (1 s); MQTT waits by these.
constexpr auto kPoll = std::chrono::milliseconds(5);
constexpr auto kGoodbye = std::chrono::milliseconds(1000);

}  // namespace

Result<std::pair<std::string, int>> parse_mqtt_url(const std::string& url) {
  using R = Result<std::pair<std::string, int>>;
  const std::string scheme = "mqtt://";
  if (url.rfind(scheme, 0) != 0)
    return R::fail("--vda5050: expected mqtt://HOST:PORT, got '" + url + "'");
  const std::string rest = url.substr(scheme.size());
  const auto colon = rest.rfind(':');
  const std::string host = colon == std::string::npos ? rest : rest.substr(0, colon);
  const std::string port = colon == std::string::npos ? "1883" : rest.substr(colon + 1);
  if (host.empty()) return R::fail("--vda5050: no host in '" + url + "'");
  if (port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos || std::stoi(port) > 65535 ||
      std::stoi(port) == 0)
    return R::fail("--vda5050: port '" + port + "' is not a number 1..65535");
  return R::ok({host, std::stoi(port)});
}

Result<AdapterConfig> adapter_config(const std::string& url, const std::string& version,
                                     const std::string& manufacturer, const std::string& map_id) {
  const auto hp = parse_mqtt_url(url);
  if (!hp) return Result<AdapterConfig>::fail(hp.error());
  AdapterConfig c;
  c.version = version == "3.0" ? Version::k3_0 : Version::k2_1;
  c.host = hp->first;
  c.port = hp->second;
  c.manufacturer = manufacturer;
  c.map_id = map_id;
  return Result<AdapterConfig>::ok(std::move(c));
}

VdaAdapter::VdaAdapter(service::VehicleService& svc, AdapterConfig cfg)
    : svc_(svc), cfg_(std::move(cfg)), w_(vocabulary(cfg_.version)) {
  const std::string iface = cfg_.interface_name.empty() ? w_.interface_name : cfg_.interface_name;
  prefix_ = fmt::format("{}/{}/{}/{}/", iface, w_.major, cfg_.manufacturer, cfg_.serial);
}

VdaAdapter::~VdaAdapter() {
  stop();
}

std::string VdaAdapter::topic(const std::string& leaf) const {
  return prefix_ + leaf;
}

std::string VdaAdapter::connection_payload(const char* state, std::int64_t header_id) const {
  return json{{"headerId", header_id},       {"timestamp", timestamp_now()},
              {"version", w_.version},       {"manufacturer", cfg_.manufacturer},
              {"serialNumber", cfg_.serial}, {"connectionState", state}}
      .dump();
}

Result<bool> VdaAdapter::start() {
  io::MqttOptions o;
  o.host = cfg_.host;
  o.port = cfg_.port;
  o.client_id = fmt::format("{}-{}-{}", cfg_.manufacturer, cfg_.serial, w_.major);
  o.keepalive_s = cfg_.keepalive_s;
  // Connection: QoS 1, retained (both versions). The will's headerId is a
  // placeholder the broker cannot update; 0 marks it as the will.
  o.will = io::MqttPublication{topic("connection"), connection_payload(w_.connection_broken, 0), 1,
                               true};
  o.birth = io::MqttPublication{topic("connection"),
                                connection_payload("ONLINE", ++header_ids_["connection"]), 1, true};
  o.subscriptions = {topic("order"), topic("instantActions")};
  o.max_payload = cfg_.limits.max_message;
  auto c = io::MqttClient::connect(o);
  if (!c) return Result<bool>::fail(c.error());
  mqtt_ = std::move(c).take();
  snapshot_ = svc_.state();
  publish_factsheet();
  publish_state();
  started_ = true;
  thread_ = std::thread([this] { run(); });
  return Result<bool>::ok(true);
}

void VdaAdapter::stop() {
  if (!started_) return;
  started_ = false;
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  mqtt_->disconnect(
      io::MqttPublication{topic("connection"),
                          connection_payload("OFFLINE", ++header_ids_["connection"]), 1, true},
      kGoodbye);
}

void VdaAdapter::run() {
  while (!stop_) {
    // Several messages per wake-up, but never an unbounded backlog per pass.
    for (int i = 0; i < 16; ++i) {
      auto m =
          mqtt_->next(i == 0 ? std::chrono::microseconds(kPoll) : std::chrono::microseconds(0));
      if (!m) break;
      snapshot_ = svc_.state();
      handle(*m);
    }
    snapshot_ = svc_.state();
    track(*snapshot_);
    const auto now = Clock::now();
    // State on every order and instant action received (each is answered: accepted, or
    // rejected with an error naming it), on every relevant change, else at the period
    // (shorter while driving).
    if (std::exchange(answer_due_, false) || change_signature(*snapshot_) != last_signature_ ||
        now >= next_state_)
      publish_state();
    if (cfg_.visualization_period > 0 && now >= next_vis_) {
      next_vis_ = now + seconds(cfg_.visualization_period);
      publish_visualization(*snapshot_);
    }
  }
}

void VdaAdapter::handle(const io::MqttMessage& m) {
  if (m.topic == topic("order"))
    on_order(m.payload);
  else if (m.topic == topic("instantActions"))
    on_instant_actions(m.payload);
  answer_due_ = true;
}

std::string VdaAdapter::change_signature(const service::ServiceState& s) const {
  // errors_added_, not the number kept: with the list full a new error keeps its size.
  std::string sig =
      fmt::format("{}|{}|{}|{}|{}|{}|{}|{}|{}|{}", order_id_, update_id_, last_node_sequence_,
                  nodes_.size(), s.driving, paused_, static_cast<int>(s.mode), s.errors.size(),
                  errors_added_, field_violation(s));
  for (const auto& a : actions_) sig += a.id + a.status;
  return sig;
}

// ---------------------------------------------------------------- orders

bool VdaAdapter::order_active() const {
  // Base nodes left to drive, or the vehicle still moving on the order's behalf.
  const bool base_left =
      std::any_of(nodes_.begin(), nodes_.end(), [](const auto& n) { return n.released; });
  return base_left ||
         (snapshot_ && snapshot_->mode != service::Mode::kIdle &&
          snapshot_->mode != service::Mode::kFault && snapshot_->mode != service::Mode::kEstop);
}

void VdaAdapter::on_order(const std::string& payload) {
  auto parsed =
      parse_order(payload, cfg_.version, cfg_.manufacturer, cfg_.serial, cfg_.map_id, cfg_.limits);
  if (!parsed) {
    add_error(parsed.error());
    return;
  }
  Order o = std::move(parsed).value();
  const service::ServiceState& s = *snapshot_;
  const auto ref = [&](std::vector<std::pair<std::string, std::string>> more = {}) {
    more.insert(more.begin(), {"orderId", o.order_id});
    more.push_back({"orderUpdateId", std::to_string(o.update_id)});
    return more;
  };
  // Every base node's tolerances must be ones the engine can meet: the position one (the
  // decision point's when docking, the others' when passed at speed), and the heading one of
  // those with a theta (the vehicle arrives at those with that heading).
  // Not the first node when it is not driven to: an update's stitching node (the current
  // order's), or where the vehicle stands (traversed at once, below).
  const double tol_m = m_from_mm(5.0);
  const OrderNode& first = o.nodes.front();
  const bool first_driven =
      o.order_id != order_id_ &&
      (Vec2{mm_from_m(first.x), mm_from_m(first.y)} - s.pose.position()).norm() >
          mm_from_m(cfg_.first_node_radius);
  for (std::size_t i = 0; i < o.base_nodes; ++i) {
    const OrderNode& n = o.nodes[i];
    if ((i > 0 || first_driven) && n.deviation_xy && *n.deviation_xy > 0 &&
        *n.deviation_xy < tol_m) {
      add_error({w_.unsupported, "WARNING",
                 fmt::format("node '{}': allowedDeviationXY {} m is below the vehicle's {} m", n.id,
                             *n.deviation_xy, tol_m),
                 ref({{"nodeId", n.id}})});
      return;
    }
    if (n.theta && n.deviation_theta && *n.deviation_theta > 0 && *n.deviation_theta < 0.01) {
      add_error(
          {w_.unsupported, "WARNING",
           fmt::format("node '{}': allowedDeviationTheta {} rad is below the vehicle's 0.01 rad",
                       n.id, *n.deviation_theta),
           ref({{"nodeId", n.id}})});
      return;
    }
  }

  const bool same = !order_id_.empty() && o.order_id == order_id_;
  if (same) {
    if (o.update_id < update_id_) {
      add_error(
          {w_.outdated_update, "WARNING",
           fmt::format("orderUpdateId {} is older than the current {}", o.update_id, update_id_),
           ref()});
      return;
    }
    if (o.update_id == update_id_) {
      // The same update again (e.g. resent): discarded; 3.0 names it, 2.1 ignores it silently.
      if (cfg_.version == Version::k3_0)
        add_error(
            {"SAME_ORDER_UPDATE_ID", "WARNING",
             fmt::format("orderUpdateId {} is already being executed; discarded", o.update_id),
             ref()});
      return;
    }
    // An update continues at the current decision point (the last base node).
    const OrderNode& first = o.nodes.front();
    if (first.id != last_base_.id || first.sequence != last_base_.sequence) {
      add_error({w_.update_rejected, "WARNING",
                 fmt::format("the update starts at '{}' ({}), not at the decision point '{}' ({})",
                             first.id, first.sequence, last_base_.id, last_base_.sequence),
                 ref({{"nodeId", first.id}})});
      return;
    }
  } else if (order_active()) {
    add_error({w_.update_rejected, "WARNING",
               fmt::format("order '{}' is still active: a new order is accepted only when idle",
                           order_id_),
               ref()});
    return;
  }

  if (paused_) {
    // Valid so far, but the engine would start driving a new mission at once: keep the newest
    // such order until stopPause (judged again then, against the state the vehicle is in then).
    // What is invalid now was rejected above, at once.
    deferred_order_ = payload;
    return;
  }
  // Accepted so far: build the new graph and the mission, then commit only if the engine agrees.
  auto old_nodes = nodes_;
  const std::string prev_last = last_node_id_;
  const auto prev_last_seq = last_node_sequence_;
  auto old_edges = edges_;
  auto old_targets = targets_;
  const auto old_done = targets_done_;
  std::vector<Target> remaining;
  if (same) {
    // Untraversed base nodes of the current order stay targets; the stitching node is one of them
    // (or already traversed when the vehicle waits at the decision point).
    for (std::size_t i = targets_done_; i < targets_.size(); ++i) remaining.push_back(targets_[i]);
    nodes_.erase(
        std::remove_if(nodes_.begin(), nodes_.end(), [](const auto& n) { return !n.released; }),
        nodes_.end());
    edges_.erase(
        std::remove_if(edges_.begin(), edges_.end(), [](const auto& e) { return !e.released; }),
        edges_.end());
    for (std::size_t i = 1; i < o.nodes.size(); ++i) nodes_.push_back(o.nodes[i]);
    for (const auto& e : o.edges) edges_.push_back(e);
    for (std::size_t i = 1; i < o.base_nodes; ++i)
      remaining.push_back({o.nodes[i].id, o.nodes[i].sequence});
    // A node the vehicle is passing right now counts as traversed: the new mission starts
    // 50 ms ahead and must not turn back to a via point just behind it.
    while (remaining.size() > 1) {
      const auto it = std::find_if(nodes_.begin(), nodes_.end(), [&](const auto& n) {
        return n.id == remaining.front().node_id && n.sequence == remaining.front().sequence;
      });
      if (it == nodes_.end() ||
          (Vec2{mm_from_m(it->x), mm_from_m(it->y)} - s.pose.position()).norm() >
              mm_from_m(cfg_.first_node_radius))
        break;
      traverse(remaining.front().node_id, remaining.front().sequence);
      remaining.erase(remaining.begin());
    }
  } else {
    nodes_ = o.nodes;
    edges_ = o.edges;
    // Standing on the first node: it is traversed at once; else it is driven to first.
    const OrderNode& n0 = o.nodes.front();
    const double r = std::max(cfg_.first_node_radius, n0.deviation_xy.value_or(0.0));
    const Vec2 here = s.pose.position();
    const bool on_it = (Vec2{mm_from_m(n0.x), mm_from_m(n0.y)} - here).norm() <= mm_from_m(r);
    for (std::size_t i = on_it ? 1 : 0; i < o.base_nodes; ++i)
      remaining.push_back({o.nodes[i].id, o.nodes[i].sequence});
    if (on_it) {
      last_node_id_ = n0.id;
      last_node_sequence_ = n0.sequence;
      nodes_.erase(nodes_.begin());
    }
  }
  targets_ = remaining;
  targets_done_ = 0;
  const std::string prev_order = order_id_;
  const auto prev_update = update_id_;
  const auto prev_last_base = last_base_;
  order_id_ = o.order_id;
  update_id_ = o.update_id;
  last_base_ = o.nodes[o.base_nodes - 1];
  if (auto err = drive_base(s)) {
    // Refused by the engine (unreachable node, E-stop...): nothing changes, no motion.
    nodes_ = std::move(old_nodes);
    edges_ = std::move(old_edges);
    targets_ = std::move(old_targets);
    targets_done_ = old_done;
    order_id_ = prev_order;
    update_id_ = prev_update;
    last_base_ = prev_last_base;
    last_node_id_ = prev_last;
    last_node_sequence_ = prev_last_seq;
    err->references.insert(err->references.begin(), {"orderId", o.order_id});
    add_error(*err);
    return;
  }
  if (!same) {
    errors_.clear();  // a new order starts with a clean slate of order errors
    actions_.erase(
        std::remove_if(actions_.begin(), actions_.end(), [](const auto& a) { return !a.instant; }),
        actions_.end());
  }
}

std::optional<VdaError> VdaAdapter::drive_base(const service::ServiceState& s) {
  if (targets_done_ >= targets_.size()) {
    mission_id_ = 0;
    return std::nullopt;  // the order's base is where the vehicle stands: nothing to drive
  }
  auto node_of = [&](const Target& t) -> const OrderNode* {
    for (const auto& n : nodes_)
      if (n.id == t.node_id && n.sequence == t.sequence) return &n;
    return nullptr;
  };
  std::vector<const OrderNode*> ns;
  for (std::size_t i = targets_done_; i < targets_.size(); ++i) {
    ns.push_back(node_of(targets_[i]));
    if (!ns.back())
      return VdaError{
          w_.invalid_order, "WARNING", "internal: lost node " + targets_[i].node_id, {}};
  }
  // The engine's trajectory has one heading profile per mission, free at via points. So a node
  // with a theta is a via point only while the heading needs no turn up to the mission's goal
  // (theta equal to the heading now and at the goal, within the node's allowedDeviationTheta);
  // a node whose theta needs a turn ends the mission: the vehicle arrives with that heading
  // and the next mission continues from there. Nodes without theta: heading free (the goal
  // keeps the heading the vehicle is to end with: the active mission's, else the current one;
  // not the estimate of the moment, which the sonars' heading swing or a turn may have moved).
  const double h = s.pose.phi;
  const double keep = s.mission && !s.mission->ended() ? s.mission->goal.phi : h;
  const auto dev = [](const OrderNode& n) { return n.deviation_theta.value_or(0.01); };
  const auto turns = [&](const OrderNode& n, double from) {
    return n.theta && std::abs(angle_diff(*n.theta, from)) > dev(n);
  };
  std::size_t end = ns.size();
  std::optional<std::size_t> last_theta_via;
  for (std::size_t i = 0; i + 1 < ns.size(); ++i) {
    if (turns(*ns[i], h)) {
      end = i + 1;
      break;
    }
    if (ns[i]->theta) last_theta_via = i;
  }
  // A goal that turns would turn the heading at the theta nodes before it too: end at the last.
  if (last_theta_via && *last_theta_via + 1 < end) {
    const OrderNode& goal = *ns[end - 1];
    if (goal.theta && turns(*ns[*last_theta_via], *goal.theta)) end = *last_theta_via + 1;
  }
  service::MissionRequest req;
  // A node passed at speed is traversed within its allowedDeviationXY: its corner's blend
  // keeps within it (none given: the vehicle's own, the scene's blend_tolerance).
  bool bounded = false;
  for (std::size_t i = 0; i + 1 < end; ++i) {
    req.via.push_back({mm_from_m(ns[i]->x), mm_from_m(ns[i]->y)});
    const double dev = ns[i]->deviation_xy.value_or(0.0);
    bounded = bounded || dev > 0;
    req.via_deviation.push_back(dev > 0 ? mm_from_m(dev) : 0.0);
  }
  if (!bounded) req.via_deviation.clear();
  const OrderNode* g = ns[end - 1];
  req.goal = world_from_map(g->x, g->y, g->theta.value_or(keep));
  // Edge maxSpeed caps the leg that ends at the edge's end node (the edge before it).
  bool capped = false;
  for (std::size_t i = 0; i < end; ++i) {
    double cap = 0;
    for (const auto& e : edges_)
      if (e.sequence + 1 == ns[i]->sequence && e.max_speed) cap = mm_from_m(*e.max_speed);
    capped = capped || cap > 0;
    req.leg_speed.push_back(cap);
  }
  if (!capped) req.leg_speed.clear();
  // The mission's goal node's own deviations are its docking tolerances.
  if (g->deviation_xy && *g->deviation_xy > 0) req.position_tolerance = mm_from_m(*g->deviation_xy);
  if (g->deviation_theta && *g->deviation_theta > 0) req.heading_tolerance = *g->deviation_theta;
  const service::CommandResult r = svc_.submit(req);
  if (r.ok()) {
    mission_id_ = r.mission_id;
    mission_first_ = targets_done_;
    mission_end_ = targets_done_ + end;
    return std::nullopt;
  }
  if (r.kind == service::CommandResult::Kind::kInvalid) {
    // "goal" or "via[i]": name the node.
    std::string node = g->id;
    if (r.field.rfind("via[", 0) == 0) {
      const std::size_t i = std::stoul(r.field.substr(4));
      if (i < end) node = ns[i]->id;
    }
    return VdaError{w_.unreachable,
                    "WARNING",
                    fmt::format("node '{}': {}", node, r.message),
                    {{"nodeId", node}}};
  }
  return VdaError{
      w_.invalid_order, "WARNING", "the vehicle cannot take an order now: " + r.message, {}};
}

void VdaAdapter::traverse(const std::string& node_id, std::int64_t sequence) {
  last_node_id_ = node_id;
  last_node_sequence_ = sequence;
  nodes_.erase(std::remove_if(nodes_.begin(), nodes_.end(),
                              [&](const auto& n) { return n.sequence <= sequence; }),
               nodes_.end());
  edges_.erase(std::remove_if(edges_.begin(), edges_.end(),
                              [&](const auto& e) { return e.sequence < sequence; }),
               edges_.end());
}

void VdaAdapter::track(const service::ServiceState& s) {
  if (mission_id_ != 0 && s.mission && s.mission->id == mission_id_) {
    const auto& m = *s.mission;
    std::size_t passed = mission_first_ + std::min(m.via_passed, mission_end_ - mission_first_ - 1);
    if (m.status == service::MissionStatus::kReached) passed = mission_end_;
    while (targets_done_ < passed) {
      traverse(targets_[targets_done_].node_id, targets_[targets_done_].sequence);
      ++targets_done_;
    }
    if (m.ended()) {
      if (m.status == service::MissionStatus::kFailed) {
        // Planning found no way (a node unreachable), or a fault: the order ends here.
        const bool planning = m.end_reason.rfind("failed: planning", 0) == 0;
        add_error({planning ? w_.unreachable : w_.fault,
                   planning ? "WARNING" : "FATAL",
                   fmt::format("order '{}': {}", order_id_, m.end_reason),
                   {{"orderId", order_id_}}});
      }
      mission_id_ = 0;
      if (m.status == service::MissionStatus::kReached && targets_done_ < targets_.size()) {
        // A node with a theta ended the mission: the next one takes the rest of the base.
        if (auto err = drive_base(s)) {
          err->references.insert(err->references.begin(), {"orderId", order_id_});
          add_error(*err);
          nodes_.clear();
          edges_.clear();
        }
      } else if (m.status != service::MissionStatus::kReached) {
        nodes_.clear();
        edges_.clear();
      }
    }
  }
  if (cancel_action_ && !s.driving && s.mode != service::Mode::kStopping &&
      s.mode != service::Mode::kMoving) {
    set_action(*cancel_action_, "cancelOrder", "FINISHED");
    cancel_action_.reset();
  }
  if (pause_action_ && !s.driving) {
    set_action(*pause_action_, "startPause", "FINISHED");
    pause_action_.reset();
  }
}

// ---------------------------------------------------------------- instant actions

void VdaAdapter::on_instant_actions(const std::string& payload) {
  auto parsed =
      parse_instant_actions(payload, cfg_.version, cfg_.manufacturer, cfg_.serial, cfg_.limits);
  if (!parsed) {
    add_error(parsed.error());
    return;
  }
  for (const auto& a : *parsed) instant(a);
}

void VdaAdapter::instant(const InstantAction& a) {
  const service::ServiceState& s = *snapshot_;
  auto fail = [&](const char* type, std::string why) {
    set_action(a.id, a.type, "FAILED", why);
    add_error({type,
               "WARNING",
               fmt::format("{} '{}': {}", a.type, a.id, why),
               {{"actionId", a.id}, {"actionType", a.type}}});
  };
  if (a.type == "startPause") {
    if (s.mode == service::Mode::kMoving) {
      const auto r = svc_.pause();
      if (!r.ok()) return fail(w_.unsupported, r.message);
      paused_ = true;
      set_action(a.id, a.type, "RUNNING");
      pause_action_ = a.id;  // finished once the vehicle stands
    } else {
      paused_ = true;
      set_action(a.id, a.type, "FINISHED");
    }
  } else if (a.type == "stopPause") {
    if (s.mode == service::Mode::kPaused) {
      const auto r = svc_.resume();
      if (!r.ok()) return fail(w_.unsupported, r.message);
    }
    paused_ = false;
    set_action(a.id, a.type, "FINISHED");
    if (deferred_order_) on_order(*std::exchange(deferred_order_, std::nullopt));
  } else if (a.type == "cancelOrder") {
    if (!order_active()) return fail(w_.no_order_to_cancel, "no order to cancel");
    if (s.mode == service::Mode::kMoving || s.mode == service::Mode::kPaused) {
      const auto r = svc_.cancel();
      if (!r.ok()) return fail(w_.invalid_order, r.message);
    }
    // The order ends now: what is left of it is no longer the vehicle's to drive.
    nodes_.clear();
    edges_.clear();
    targets_.clear();
    targets_done_ = 0;
    mission_id_ = 0;
    paused_ = false;
    deferred_order_.reset();
    set_action(a.id, a.type, "RUNNING");
    cancel_action_ = a.id;
  } else if (a.type == "stateRequest") {
    set_action(a.id, a.type, "FINISHED");
  } else if (a.type == "factsheetRequest") {
    publish_factsheet();
    set_action(a.id, a.type, "FINISHED");
  } else if (a.type == w_.init_position) {
    // The tracker localises the vehicle absolutely; a pose set by hand would
    // only fight it (and the estimator rejects jumps).
    fail(w_.unsupported, "the vehicle is localised by the tracker; its pose cannot be set");
  } else {
    fail(w_.unsupported, "instant action '" + a.type + "' is not supported");
  }
}

void VdaAdapter::set_action(const std::string& id, const std::string& type,
                            const std::string& status, const std::string& result, bool instant) {
  for (auto& a : actions_)
    if (a.id == id && a.type == type) {
      a.status = status;
      a.result = result;
      return;
    }
  actions_.push_back({id, type, status, result, instant});
  while (actions_.size() > kMaxActions) actions_.erase(actions_.begin());
}

void VdaAdapter::add_error(VdaError e) {
  ++errors_added_;
  errors_.push_back(std::move(e));
  while (errors_.size() > kMaxErrors) errors_.erase(errors_.begin());
}

// ---------------------------------------------------------------- messages

json VdaAdapter::header(const std::string& leaf) {
  return {{"headerId", ++header_ids_[leaf]},
          {"timestamp", timestamp_now()},
          {"version", w_.version},
          {"manufacturer", cfg_.manufacturer},
          {"serialNumber", cfg_.serial}};
}

void VdaAdapter::publish(const std::string& leaf, json j, int qos, bool retain) {
  // publish() only queues; a refused message (broker away) is dropped, the next state follows.
  (void)mqtt_->publish({topic(leaf), j.dump(), qos, retain});
}

void VdaAdapter::publish_state() {
  const service::ServiceState& s = *snapshot_;
  const bool v3 = cfg_.version == Version::k3_0;
  json j = header("state");
  last_state_header_ = j["headerId"].get<std::int64_t>();
  j["orderId"] = order_id_;
  j["orderUpdateId"] = update_id_;
  j["lastNodeId"] = last_node_id_;
  j["lastNodeSequenceId"] = last_node_sequence_;
  json nodes = json::array(), edges = json::array();
  for (const auto& n : nodes_) {
    json p{{"x", n.x}, {"y", n.y}, {"mapId", n.map_id}};
    if (n.theta) p["theta"] = *n.theta;
    nodes.push_back({{"nodeId", n.id},
                     {"sequenceId", n.sequence},
                     {"released", n.released},
                     {"nodePosition", p}});
  }
  for (const auto& e : edges_)
    edges.push_back({{"edgeId", e.id}, {"sequenceId", e.sequence}, {"released", e.released}});
  j["nodeStates"] = nodes;
  j["edgeStates"] = edges;
  j["driving"] = s.driving;
  j["paused"] = paused_;
  j["newBaseRequest"] = false;
  json order_actions = json::array(), instant_actions = json::array();
  for (const auto& a : actions_) {
    json x{{"actionId", a.id}, {"actionType", a.type}, {"actionStatus", a.status}};
    if (!a.result.empty()) x[v3 ? "actionResult" : "resultDescription"] = a.result;
    (a.instant && v3 ? instant_actions : order_actions).push_back(x);
  }
  j["actionStates"] = order_actions;
  if (v3) {
    j["instantActionStates"] = instant_actions;
    j["powerSupply"] = {{"stateOfCharge", 100.0},
                        {"charging", false}};  // mains-powered lab vehicle
  } else {
    j["batteryState"] = {{"batteryCharge", 100.0}, {"charging", false}};
  }
  j["operatingMode"] = "AUTOMATIC";
  json errors = json::array();
  for (const auto& e : errors_) {
    json x{{"errorType", e.type}, {"errorLevel", e.level}, {"errorDescription", e.description}};
    if (!e.references.empty()) x["errorReferences"] = references(e.references);
    errors.push_back(x);
  }
  for (const auto& f : s.errors) {
    const bool estop = f.code == service::FaultCode::kEstop;
    const bool loc = f.code == service::FaultCode::kPoseLost;
    errors.push_back(
        {{"errorType", estop ? (v3 ? "EMERGENCY_STOP" : "emergencyStop")
                       : loc ? w_.localization
                             : w_.fault},
         {"errorLevel", "FATAL"},
         {"errorDescription", fmt::format("{}: {}", service::fault_code_name(f.code), f.message)}});
  }
  j["errors"] = errors;
  const bool estop = s.mode == service::Mode::kEstop;
  if (v3)
    j["safetyState"] = {{"activeEmergencyStop", estop ? "REMOTE" : "NONE"},
                        {"fieldViolation", field_violation(s)}};
  else
    j["safetyState"] = {{"eStop", estop ? "REMOTE" : "NONE"},
                        {"fieldViolation", field_violation(s)}};
  const bool localised = s.tracker.ok;
  json pos{{"x", m_from_mm(s.pose.x)},
           {"y", m_from_mm(s.pose.y)},
           {"theta", wrap_angle(s.pose.phi)},
           {"mapId", cfg_.map_id}};
  pos[v3 ? "localized" : "positionInitialized"] = localised;
  j[w_.position_key] = pos;
  const Twist2 v = vehicle_velocity_m(s.pose, s.velocity);
  j["velocity"] = {{"vx", v.vx}, {"vy", v.vy}, {"omega", v.omega}};
  publish("state", std::move(j), 0, false);
  ++states_published_;
  last_signature_ = change_signature(s);
  next_state_ = Clock::now() + seconds(s.driving ? cfg_.state_period_driving : cfg_.state_period);
}

void VdaAdapter::publish_visualization(const service::ServiceState& s) {
  const bool v3 = cfg_.version == Version::k3_0;
  json j = header("visualization");
  if (v3) j["referenceStateHeaderId"] = last_state_header_;
  json pos{{"x", m_from_mm(s.pose.x)},
           {"y", m_from_mm(s.pose.y)},
           {"theta", wrap_angle(s.pose.phi)},
           {"mapId", cfg_.map_id}};
  pos[v3 ? "localized" : "positionInitialized"] = s.tracker.ok;
  j[w_.position_key] = pos;
  const Twist2 v = vehicle_velocity_m(s.pose, s.velocity);
  j["velocity"] = {{"vx", v.vx}, {"vy", v.vy}, {"omega", v.omega}};
  publish("visualization", std::move(j), 0, false);
}

void VdaAdapter::publish_factsheet() {
  json j = header("factsheet");
  j.update(factsheet_body(cfg_.version, svc_.scene(), cfg_.limits, cfg_.state_period,
                          cfg_.visualization_period));
  publish("factsheet", std::move(j), 0, true);
}

json factsheet_body(Version v, const Scene& scene, const Limits& lim, double state_period,
                    double visualization_period) {
  const bool v3 = v == Version::k3_0;
  const double d = m_from_mm(2 * scene.vehicle_radius);
  json f;
  f["typeSpecification"] = {
      {"seriesName", "mecanum"},
      {"seriesDescription", "omnidirectional Mecanum-wheel vehicle, tracker-localised"},
      {v3 ? "mobileRobotKinematics" : "agvKinematic", v3 ? "OMNIDIRECTIONAL" : "OMNI"},
      {v3 ? "mobileRobotClass" : "agvClass", "CARRIER"},
      {v3 ? "maximumLoadMass" : "maxLoadMass", 0.0},
      {"localizationTypes", json::array({"NATURAL"})},
      {"navigationTypes", json::array({v3 ? "FREELY_NAVIGATING" : "AUTONOMOUS"})}};
  const double vmax = m_from_mm(scene.limits.v), amax = m_from_mm(scene.limits.a);
  if (v3)
    f["physicalParameters"] = {{"minimumSpeed", 0.0},
                               {"maximumSpeed", vmax},
                               {"maximumAngularSpeed", scene.limits.omega},
                               {"maximumAcceleration", amax},
                               {"maximumDeceleration", amax},
                               {"minimumHeight", 0.0},
                               {"maximumHeight", 0.2},
                               {"width", d},
                               {"length", d}};
  else
    f["physicalParameters"] = {{"speedMin", 0.0},
                               {"speedMax", vmax},
                               {"accelerationMax", amax},
                               {"decelerationMax", amax},
                               {"heightMax", 0.2},
                               {"width", d},
                               {"length", d}};
  const json arrays{{"order.nodes", lim.max_nodes},
                    {"order.edges", lim.max_edges},
                    {"node.actions", 0},
                    {"edge.actions", 0},
                    {"instantActions", lim.max_instant_actions},
                    {"state.actionStates", 64},
                    {"state.errors", 32}};
  if (v3)
    f["protocolLimits"] = {
        {"maximumStringLengths",
         {{"maximumMessageLength", lim.max_message}, {"maximumIdLength", lim.max_id}}},
        {"maximumArrayLengths", arrays},
        {"timing",
         {{"minimumOrderInterval", 0.1},
          {"minimumStateInterval", 0.02},
          {"defaultStateInterval", state_period},
          {"visualizationInterval", visualization_period}}}};
  else
    f["protocolLimits"] = {{"maxStringLens", {{"msgLen", lim.max_message}, {"idLen", lim.max_id}}},
                           {"maxArrayLens", arrays},
                           {"timing",
                            {{"minOrderInterval", 0.1},
                             {"minStateInterval", 0.02},
                             {"defaultStateInterval", state_period},
                             {"visualizationInterval", visualization_period}}}};
  json acts = json::array();
  const std::vector<std::pair<const char*, const char*>> supported{
      {"startPause", "stop along the path and hold"},
      {"stopPause", "continue along the same path"},
      {"cancelOrder", "stop as soon as possible along the path; the order ends"},
      {"stateRequest", "publish a state now"},
      {"factsheetRequest", "publish the factsheet now"}};
  for (const auto& [type, what] : supported) {
    json a{{"actionType", type},
           {"actionDescription", what},
           {"actionScopes", json::array({"INSTANT"})}};
    // 2.1's schema declares blockingTypes an array whose value must be one of three strings:
    // no value validates, so the optional field is left out there.
    if (v3) a["blockingTypes"] = json::array({"NONE"});
    if (v3) {
      a["pauseAllowed"] = false;
      a["cancelAllowed"] = false;
    }
    acts.push_back(a);
  }
  f["protocolFeatures"] = {{"optionalParameters", json::array()},
                           {v3 ? "mobileRobotActions" : "agvActions", acts}};
  f[v3 ? "mobileRobotGeometry" : "agvGeometry"] = json::object();
  f["loadSpecification"] = json::object();
  return f;
}

}  // namespace mecanum::vda5050
