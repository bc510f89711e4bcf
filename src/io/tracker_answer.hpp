#pragma once
// The tracker's answers, judged without the network (docs/tracker-api.md): an
// HTTP status and a body in, a JSON value or a body pose (or the typed reason
// why not) out. Pure, so that the fuzzer and the tests feed it any bytes.

#include <string>

#include <nlohmann/json.hpp>

#include "io/tracker_client.hpp"

namespace mecanum::io {

/// The answer to GET `target` with HTTP `status` and `body` (at most
/// TrackerClient::kMaxAnswerBytes, the caller cuts): the JSON value for a 200
/// with JSON, kNotFound / kHttpStatus by the status (whatever the body), kGarbage else.
TrackerResult<nlohmann::json> tracker_json_answer(const std::string& target, int status,
                                                  const std::string& body);

/// The body pose in the JSON answer to /data?body=`dist`: x, y within
/// TrackerClient::kMaxCoordinate, phi within 4 pi, optional dist and t. kGarbage else.
TrackerResult<TrackerBody> tracker_body_from_json(const std::string& target,
                                                  const nlohmann::json& j, double dist);

}  // namespace mecanum::io
