#include "io/http_server.hpp"

#include <httplib.h>

#include <fmt/format.h>

namespace mecanum::io {

HttpServer::HttpServer(HttpHandler handler)
    : server_(std::make_unique<httplib::Server>()), handler_(std::move(handler)) {
  server_->Get(".*", [this](const httplib::Request& req, httplib::Response& res) {
    // The raw query (2dTracker queries such as "body=53$5" or "markers" are not key=value lists).
    const auto q = req.target.find('?');
    const std::string query = q == std::string::npos ? "" : req.target.substr(q + 1);
    const HttpResponse r = handler_(req.path, query);
    res.status = r.status;
    res.set_content(r.body, r.content_type.c_str());
  });
  server_->set_read_timeout(2, 0);
  server_->set_write_timeout(2, 0);
}

HttpServer::~HttpServer() {
  stop();
}

Result<int> HttpServer::start(const std::string& host, int port) {
  const int bound = port == 0 ? server_->bind_to_any_port(host.c_str())
                              : (server_->bind_to_port(host.c_str(), port) ? port : -1);
  if (bound < 0)
    return Result<int>::fail(fmt::format("cannot listen on {}:{} (in use?)", host, port));
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  // bind_to_port already listens: connections queue until the thread accepts them.
  return Result<int>::ok(bound);
}

void HttpServer::stop() {
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace mecanum::io
