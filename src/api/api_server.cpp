#include "api/api_server.hpp"

#include <chrono>
#include <fstream>

#include <fmt/format.h>

#include "api/console_assets.hpp"
#include "api/state_json.hpp"

namespace mecanum::api {
namespace {

using io::HttpMethod;
using io::HttpResponse;
using nlohmann::json;

/// The engine's answer as HTTP: 200/201 with the mode, or the refusal with its status.
HttpResponse answer(const service::CommandResult& r, int ok_status = 200) {
  using K = service::CommandResult::Kind;
  json body = {{"mode", service::mode_name(r.mode)}};
  if (r.kind == K::kOk) {
    if (ok_status == 201) body["id"] = r.mission_id;
    body["message"] = r.message;
    return HttpResponse::json(ok_status, body.dump());
  }
  body["error"] = r.message;
  if (!r.field.empty()) body["field"] = r.field;
  const int status = r.kind == K::kInvalid ? 422 : r.kind == K::kConflict ? 409 : 503;
  return HttpResponse::json(status, body.dump());
}

HttpResponse bad_request(const std::string& message) {
  const auto colon = message.find(':');
  json body = {{"error", message}};
  if (colon != std::string::npos) body["field"] = message.substr(0, colon);
  return HttpResponse::json(400, body.dump());
}

/// GET of a console file; "/" is the console itself.
HttpResponse console_file(const std::string& path) {
  if (path.rfind("/api/", 0) == 0) return HttpResponse::error(404, "no such endpoint: " + path);
  const std::string p = path == "/" ? "/index.html" : path;
  for (const auto& a : console_assets())
    if (a.path == p) {
      HttpResponse r;
      r.content_type = std::string(a.content_type);
      r.body = std::string(a.body);
      r.headers.emplace_back("Cache-Control", "no-cache");  // a new build shows at once
      return r;
    }
  return HttpResponse::error(404, "no such file: " + path);
}

}  // namespace

ApiServer::ApiServer(service::VehicleService& service, ApiOptions options)
    : service_(service), options_(std::move(options)), server_(options_.http) {
  for (const char* p :
       {"/api/state", "/api/missions", "/api/scene", "/api/scene.yaml", "/api/obstacles"})
    server_.route(HttpMethod::get, p, [this, p](const io::HttpRequest& r) {
      return handle(HttpMethod::get, p, r.body);
    });
  for (const char* p : {"/api/missions", "/api/pause", "/api/resume", "/api/cancel", "/api/estop",
                        "/api/unlock", "/api/scene/save"})
    server_.route(HttpMethod::post, p, [this, p](const io::HttpRequest& r) {
      return handle(HttpMethod::post, p, r.body);
    });
  server_.route(HttpMethod::put, "/api/obstacles", [this](const io::HttpRequest& r) {
    return handle(HttpMethod::put, "/api/obstacles", r.body);
  });
  // The console at / (its files are compiled in); anything else under /api/
  // is an unknown endpoint, answered in JSON like every API error.
  server_.route_prefix(HttpMethod::get, "/", [this](const io::HttpRequest& r) {
    return handle(HttpMethod::get, r.path, r.body);
  });
  events_ = server_.event_stream("/api/events");
}

ApiServer::~ApiServer() {
  stop();
}

io::HttpResponse ApiServer::handle(HttpMethod method, const std::string& path,
                                   const std::string& body) {
  if (method == HttpMethod::get && path == "/api/state")
    return HttpResponse::json(200, to_json(*service_.state()).dump());
  if (method == HttpMethod::get && path == "/api/missions") {
    json a = json::array();
    for (const auto& m : service_.history()) a.push_back(to_json(m));
    const auto s = service_.state();
    return HttpResponse::json(
        200,
        json{{"current", s->mission && !s->mission->ended() ? to_json(*s->mission) : json(nullptr)},
             {"ended", a}}
            .dump());
  }
  if (method == HttpMethod::get && path == "/api/scene") {
    const auto s = service_.state();
    return HttpResponse::json(
        200, scene_json(service_.scene(),
                        s->virtual_obstacles ? *s->virtual_obstacles : std::vector<Obstacle>{})
                 .dump());
  }
  if (method == HttpMethod::get && path == "/api/scene.yaml") {
    const auto s = service_.state();
    HttpResponse r;
    r.content_type = "application/yaml; charset=utf-8";
    r.body = scene_yaml(service_.scene(),
                        s->virtual_obstacles ? *s->virtual_obstacles : std::vector<Obstacle>{});
    r.headers.emplace_back("Content-Disposition", "attachment; filename=\"scene.yaml\"");
    return r;
  }
  if (method == HttpMethod::get && path == "/api/obstacles") {
    const auto s = service_.state();
    return HttpResponse::json(
        200,
        json{{"obstacles", s->virtual_obstacles ? to_json(*s->virtual_obstacles) : json::array()}}
            .dump());
  }
  if (method == HttpMethod::put && path == "/api/obstacles") {
    auto obs = parse_obstacles(body);
    if (!obs) return bad_request(obs.error());
    auto r = service_.set_obstacles(*obs);
    if (!r.ok()) return answer(r);
    return HttpResponse::json(200, json{{"mode", service::mode_name(r.mode)},
                                        {"message", r.message},
                                        {"obstacles", to_json(*obs)}}
                                       .dump());
  }
  if (method == HttpMethod::get) return console_file(path);
  if (method != HttpMethod::post) return HttpResponse::error(405, "method not allowed");
  if (path == "/api/scene/save") {
    if (!body.empty()) {
      const json j = json::parse(body, nullptr, false);
      if (j.is_discarded() || !j.is_object() || !j.empty())
        return bad_request("body: this command takes no arguments (send nothing or {})");
    }
    if (options_.scene_out.empty())
      return HttpResponse::json(
          409, json{{"error",
                     "no --scene-out path was given to the service: use the download "
                     "(GET /api/scene.yaml)"}}
                   .dump());
    const auto s = service_.state();
    const std::string text = scene_yaml(
        service_.scene(), s->virtual_obstacles ? *s->virtual_obstacles : std::vector<Obstacle>{});
    // Written beside the target, then renamed: a reader never sees half a file.
    const std::string tmp = options_.scene_out + ".tmp";
    {
      std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
      f << text;
      if (!f.flush())
        return HttpResponse::json(500,
                                  json{{"error", "cannot write " + options_.scene_out}}.dump());
    }
    if (std::rename(tmp.c_str(), options_.scene_out.c_str()) != 0)
      return HttpResponse::json(500, json{{"error", "cannot write " + options_.scene_out}}.dump());
    return HttpResponse::json(
        200, json{{"path", options_.scene_out}, {"message", "scene saved"}}.dump());
  }
  if (path == "/api/missions") {
    auto req = parse_mission(body);
    if (!req) return bad_request(req.error());
    return answer(service_.submit(*req), 201);
  }
  // Control commands take no arguments: an empty body or {}.
  if (!body.empty()) {
    const json j = json::parse(body, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.empty())
      return bad_request("body: this command takes no arguments (send nothing or {})");
  }
  if (path == "/api/pause") return answer(service_.pause());
  if (path == "/api/resume") return answer(service_.resume());
  if (path == "/api/cancel") return answer(service_.cancel());
  if (path == "/api/estop") return answer(service_.estop());
  if (path == "/api/unlock") return answer(service_.unlock());
  return HttpResponse::error(404, "no such endpoint: " + path);
}

Result<int> ApiServer::start(const std::string& host, int port) {
  auto r = server_.start(host, port);
  if (!r) return r;
  running_ = true;
  publisher_ = std::thread([this] { publisher(); });
  return r;
}

void ApiServer::publisher() {
  // JSON is built here, off the control loop, from the newest snapshot.
  const auto period = std::chrono::duration<double>(1.0 / options_.event_rate_hz);
  auto next = std::chrono::steady_clock::now();
  while (running_) {
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
    if (events_->open_streams() > 0) events_->publish(to_json(*service_.state()).dump());
  }
}

void ApiServer::stop() {
  running_ = false;
  if (publisher_.joinable()) publisher_.join();
  server_.stop();
}

}  // namespace mecanum::api
