#include "io/tracker_answer.hpp"

#include <cmath>

#include <fmt/format.h>

namespace mecanum::io {
namespace {

/// At most `n` characters of an answer for a message, without control bytes.
std::string excerpt(const std::string& s, std::size_t n = 120) {
  std::string out = s.substr(0, n);
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return s.size() > n ? out + "..." : out;
}

}  // namespace

TrackerResult<nlohmann::json> tracker_json_answer(const std::string& target, int status,
                                                  const std::string& body) {
  using R = TrackerResult<nlohmann::json>;
  if (body.size() > TrackerClient::kMaxAnswerBytes)
    return R::fail(TrackerError::kGarbage,
                   fmt::format("tracker answered {} with more than {} bytes: garbage", target,
                               TrackerClient::kMaxAnswerBytes));
  nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  if (status != 200) {
    // Any body, JSON or not: the status decides (a 500 page is server trouble, not garbage).
    const std::string why =
        !j.is_discarded() && j.is_object() && j.contains("error") && j["error"].is_string()
            ? excerpt(j["error"].get<std::string>())
            : excerpt(body);
    return R::fail(status == 404 ? TrackerError::kNotFound : TrackerError::kHttpStatus,
                   fmt::format("tracker: HTTP {} for {}: {}", status, target, why));
  }
  if (j.is_discarded())
    return R::fail(TrackerError::kGarbage,
                   fmt::format("tracker answered {} with something that is not JSON (garbage): {}",
                               target, excerpt(body, 60)));
  return R::ok(std::move(j));
}

TrackerResult<TrackerBody> tracker_body_from_json(const std::string& target,
                                                  const nlohmann::json& j, double dist) {
  using R = TrackerResult<TrackerBody>;
  auto number = [&](const char* key, double& out, double limit) {
    if (!j.is_object()) return false;
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number()) return false;
    out = it->get<double>();
    return std::isfinite(out) && std::abs(out) <= limit;
  };
  TrackerBody b;
  // phi within a few turns: the documented answer is wrapped; anything else is not a heading.
  if (!number("x", b.pose.x, TrackerClient::kMaxCoordinate) ||
      !number("y", b.pose.y, TrackerClient::kMaxCoordinate) || !number("phi", b.pose.phi, 4 * M_PI))
    return R::fail(TrackerError::kGarbage, fmt::format("tracker answered garbage for {}: {}",
                                                       target, excerpt(j.dump(), 120)));
  if (!number("dist", b.dist, TrackerClient::kMaxCoordinate)) b.dist = dist;
  if (double t = 0; number("t", t, 1e12)) b.t_server = t;
  return R::ok(b);
}

}  // namespace mecanum::io
