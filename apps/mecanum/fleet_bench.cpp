#include "fleet_bench.hpp"

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <regex>

#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "planning/cspace.hpp"
#include "session.hpp"
#include "vda5050/protocol.hpp"

namespace mecanum::cli {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

/// One order of the benchmark and what became of it.
struct OrderRecord {
  std::size_t vehicle = 0;
  int round = 0;
  bool drive = false;
  std::string id;
  Clock::time_point sent;
  enum class Outcome { kNone, kAccepted, kRejected } outcome = Outcome::kNone;
  double ms = 0;       ///< sent -> answering state (as the fleet client receives it)
  std::string reason;  ///< rejected: errorType: errorDescription; none: the vehicle's state
};

const char* outcome_name(OrderRecord::Outcome o) {
  switch (o) {
    case OrderRecord::Outcome::kAccepted:
      return "accepted";
    case OrderRecord::Outcome::kRejected:
      return "rejected";
    case OrderRecord::Outcome::kNone:
      break;
  }
  return "unanswered";
}

// Readers of what arrives from the broker (anyone may publish there): a missing or wrong-typed
// field reads as absent, never as an exception.
std::string text(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string{};
}
std::size_t count(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_array() ? it->size() : 0;
}
/// `driving`, true unless the state says false (a state without it is not idle).
bool driving(const json& j) {
  const auto it = j.find("driving");
  return it == j.end() || !it->is_boolean() || it->get<bool>();
}

/// The error of `state` that references order `id` ("errorType: errorDescription"), or "".
std::string rejection_of(const json& state, const std::string& id) {
  const auto errors = state.find("errors");
  if (errors == state.end() || !errors->is_array()) return {};
  for (const auto& e : *errors) {
    if (!e.is_object()) continue;
    const auto refs = e.find("errorReferences");
    if (refs == e.end() || !refs->is_array()) continue;
    for (const auto& r : *refs)
      if (r.is_object() && text(r, "referenceKey") == "orderId" && text(r, "referenceValue") == id)
        return text(e, "errorType") + ": " + text(e, "errorDescription");
  }
  return {};
}

/// What the vehicle was doing, for an order it did not answer: its last state as the fleet saw
/// it and its engine's view.
std::string vehicle_summary(const json* last, const service::ServiceState& s) {
  std::string out;
  if (last)
    out = fmt::format("last state: orderId '{}', {} nodeStates, driving {}, {} errors; ",
                      text(*last, "orderId"), count(*last, "nodeStates"), driving(*last),
                      count(*last, "errors"));
  else
    out = "no state received; ";
  out += fmt::format("engine: mode {}, safety {} ({})", service::mode_name(s.mode),
                     service::safety_mode_name(s.safety.mode), s.safety.reason);
  if (s.mission)
    out += fmt::format(", mission {} {} {}", s.mission->id,
                       service::mission_status_name(s.mission->status), s.mission->end_reason);
  return out;
}

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return NAN;
  return sorted[std::min(sorted.size() - 1,
                         static_cast<std::size_t>(p * static_cast<double>(sorted.size())))];
}

}  // namespace

int run_fleet_bench(const FleetBenchOptions& o, const vda5050::AdapterConfig& base,
                    std::vector<FleetVehicle>& fleet, const Scene& scene) {
  const bool v3 = base.version == vda5050::Version::k3_0;
  const auto& w = vda5050::vocabulary(base.version);
  io::MqttOptions mo;
  mo.host = base.host;
  mo.port = base.port;
  mo.client_id = fmt::format("fleet-bench-{}", getpid());
  mo.subscriptions = {fmt::format("{}/{}/{}/+/state", w.interface_name, w.major, o.manufacturer)};
  mo.max_queue = 100000;
  auto c = io::MqttClient::connect(mo);
  if (!c) throw UsageError(c.error());
  auto client = std::move(c).take();
  std::ofstream log;
  if (!o.log_path.empty()) {
    log.open(o.log_path);
    if (!log) throw UsageError("--bench-log: cannot write '" + o.log_path + "'");
  }
  std::map<std::string, std::size_t> index;  // serial -> vehicle
  for (std::size_t i = 0; i < fleet.size(); ++i) index[fleet[i].serial] = i;
  const ConfigurationSpace space(scene);
  std::vector<OrderRecord> records;
  std::vector<json> last(fleet.size());                      // newest state per vehicle
  std::vector<std::size_t> pending(fleet.size(), SIZE_MAX);  // record of this round's order
  std::size_t cancelled = 0, stuck_rounds = 0;
  const double cpu0 = cpu_seconds();
  const auto wall0 = Clock::now();

  // Reads states until done() or the bound; each state answers its vehicle's pending order.
  auto receive = [&](const std::function<bool()>& done, double seconds) {
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (!done() && Clock::now() < end && signal_exit_code() == 0) {
      auto m = client->next(std::chrono::milliseconds(5));
      if (!m) continue;
      const auto now = Clock::now();
      json j = json::parse(m->payload, nullptr, false);
      if (!j.is_object()) continue;
      const auto it = index.find(text(j, "serialNumber"));
      if (it == index.end()) continue;
      const std::size_t v = it->second;
      if (pending[v] != SIZE_MAX) {
        OrderRecord& r = records[pending[v]];
        const std::string rejected = rejection_of(j, r.id);
        if (text(j, "orderId") == r.id && rejected.empty()) {
          r.outcome = OrderRecord::Outcome::kAccepted;
        } else if (!rejected.empty()) {
          r.outcome = OrderRecord::Outcome::kRejected;
          r.reason = rejected;
        }
        if (r.outcome != OrderRecord::Outcome::kNone) {
          r.ms = ms_between(r.sent, now);
          pending[v] = SIZE_MAX;
        }
      }
      last[v] = std::move(j);
    }
    return done();
  };
  auto all_answered = [&] {
    return std::all_of(pending.begin(), pending.end(), [](auto p) { return p == SIZE_MAX; });
  };
  // Idle as the fleet sees it: the vehicle's last state has no nodes left and does not drive.
  auto idle = [](const json& j) {
    return j.is_object() && count(j, "nodeStates") == 0 && !driving(j);
  };
  auto all_idle = [&] { return std::all_of(last.begin(), last.end(), idle); };

  for (int round = 0; round < o.rounds && signal_exit_code() == 0; ++round) {
    // Even rounds drive (the engine plans: in simulation inline, so planning is part of the
    // latency), alternately drive_mm along +x and back; odd rounds are one node where the
    // vehicle stands (the protocol path alone).
    const bool drive = round % 2 == 0;
    for (std::size_t i = 0; i < fleet.size(); ++i) {
      const auto& v = fleet[i];
      const Pose2 here = v.svc->state()->pose;
      const Vec2 to = v.start.position() + Vec2{(round / 2) % 2 == 0 ? o.drive_mm : 0.0, 0.0};
      json nodes = json::array(), edges = json::array();
      auto nodepos = [&](Vec2 p) {
        return json{
            {"x", vda5050::m_from_mm(p.x)}, {"y", vda5050::m_from_mm(p.y)}, {"mapId", base.map_id}};
      };
      nodes.push_back({{"nodeId", "a"},
                       {"sequenceId", 0},
                       {"released", true},
                       {"nodePosition", nodepos(here.position())},
                       {"actions", json::array()}});
      if (drive && space.point_free(to)) {
        nodes.push_back({{"nodeId", "b"},
                         {"sequenceId", 2},
                         {"released", true},
                         {"nodePosition", nodepos(to)},
                         {"actions", json::array()}});
        json e{{"edgeId", "ab"}, {"sequenceId", 1}, {"released", true}, {"actions", json::array()}};
        if (!v3) {
          e["startNodeId"] = "a";
          e["endNodeId"] = "b";
        }
        edges.push_back(e);
      }
      OrderRecord r;
      r.vehicle = i;
      r.round = round;
      r.drive = drive;
      r.id = fmt::format("bench-{}-{}", round, i);
      const json order{{"headerId", round + 1},
                       {"timestamp", "2026-01-01T00:00:00.000Z"},
                       {"version", w.version},
                       {"manufacturer", o.manufacturer},
                       {"serialNumber", v.serial},
                       {"orderId", r.id},
                       {"orderUpdateId", 0},
                       {"nodes", nodes},
                       {"edges", edges}};
      r.sent = Clock::now();
      pending[i] = records.size();
      records.push_back(std::move(r));
      if (!client->publish({v.vda->topic("order"), order.dump(), 0, false}))
        records.back().reason = "the bench could not publish the order";
    }
    receive(all_answered, o.answer_timeout_s);
    for (std::size_t i = 0; i < fleet.size(); ++i)
      if (pending[i] != SIZE_MAX) {
        records[pending[i]].reason +=
            vehicle_summary(last[i].is_object() ? &last[i] : nullptr, *fleet[i].svc->state());
        pending[i] = SIZE_MAX;
      }
    // The next order would be refused while this one is active: wait for every vehicle. One
    // that does not finish (blocked by its neighbours, say) gets what a fleet controller would
    // send: cancelOrder, and the bench waits for that to end the order.
    if (!receive(all_idle, o.idle_timeout_s)) {
      for (std::size_t i = 0; i < fleet.size(); ++i) {
        const auto& j = last[i];
        if (idle(j)) continue;
        ++cancelled;
        fmt::print("  round {}: {} not idle after {:.0f} s, cancelled: {}\n", round,
                   fleet[i].serial, o.idle_timeout_s,
                   vehicle_summary(j.is_object() ? &j : nullptr, *fleet[i].svc->state()));
        const json cancel{{"headerId", round + 1},
                          {"timestamp", "2026-01-01T00:00:00.000Z"},
                          {"version", w.version},
                          {"manufacturer", o.manufacturer},
                          {"serialNumber", fleet[i].serial},
                          {"actions", json::array({{{"actionId", fmt::format("cancel-{}", round)},
                                                    {"actionType", "cancelOrder"},
                                                    {"blockingType", "NONE"}}})}};
        (void)client->publish({fleet[i].vda->topic("instantActions"), cancel.dump(), 0, false});
      }
      if (!receive(all_idle, o.idle_timeout_s)) ++stuck_rounds;
    }
  }
  const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
  const double cpu = cpu_seconds() - cpu0;

  std::vector<double> all, driving, standing;
  std::size_t accepted = 0, rejected = 0, unanswered = 0;
  std::map<std::string, std::size_t> reasons;
  for (const auto& r : records) {
    if (log)
      log << json{{"round", r.round},  {"serial", fleet[r.vehicle].serial},  {"orderId", r.id},
                  {"drive", r.drive},  {"outcome", outcome_name(r.outcome)}, {"ms", r.ms},
                  {"reason", r.reason}}
                 .dump()
          << '\n';
    if (r.outcome == OrderRecord::Outcome::kNone) {
      ++unanswered;
      continue;
    }
    all.push_back(r.ms);
    (r.drive ? driving : standing).push_back(r.ms);
    if (r.outcome == OrderRecord::Outcome::kAccepted) {
      ++accepted;
    } else {
      ++rejected;
      // The kind of rejection: its text with the numbers (ids, distances) left out.
      ++reasons[std::regex_replace(r.reason, std::regex("[0-9]+(\\.[0-9]+)?"), "#")];
    }
  }
  for (auto* l : {&all, &driving, &standing}) std::sort(l->begin(), l->end());
  fmt::print(
      "bench: {} vehicles, {} rounds, {:.1f} s wall: {} orders sent, {} accepted, {} "
      "rejected, {} unanswered\n",
      fleet.size(), o.rounds, wall, records.size(), accepted, rejected, unanswered);
  for (const auto& [why, n] : reasons) fmt::print("  rejected {} x: {}\n", n, why);
  std::size_t shown = 0;
  for (const auto& r : records)
    if (r.outcome == OrderRecord::Outcome::kNone && shown++ < 10)
      fmt::print("  unanswered {} ({}): {}\n", r.id, fleet[r.vehicle].serial, r.reason);
  fmt::print(
      "  order -> first answering state: p50 {:.1f} ms  p95 {:.1f} ms  p99 {:.1f} ms  max {:.1f} "
      "ms\n",
      percentile(all, 0.5), percentile(all, 0.95), percentile(all, 0.99),
      all.empty() ? NAN : all.back());
  fmt::print("  orders that drive (planning inline in simulation): p50 {:.1f} ms  p99 {:.1f} ms\n",
             percentile(driving, 0.5), percentile(driving, 0.99));
  fmt::print("  orders at the standing node (no planning):         p50 {:.1f} ms  p99 {:.1f} ms\n",
             percentile(standing, 0.5), percentile(standing, 0.99));
  fmt::print(
      "  orders not finished within {:.0f} s (cancelled): {}; rounds still not idle after "
      "the cancel: {}\n",
      o.idle_timeout_s, cancelled, stuck_rounds);
  fmt::print("  CPU of this process: {:.1f} % of a core over {:.1f} s = {:.2f} % per vehicle\n",
             100 * cpu / wall, wall, 100 * cpu / wall / static_cast<double>(fleet.size()));
  std::fflush(stdout);
  return unanswered == 0 && signal_exit_code() == 0 ? 0 : 5;
}

}  // namespace mecanum::cli
