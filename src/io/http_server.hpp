#pragma once
// A small HTTP server on cpp-httplib for GET endpoints, bound to loopback
// (or a given address), served from its own thread.

#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "core/result.hpp"

namespace httplib {
class Server;
}

namespace mecanum::io {

struct HttpResponse {
  int status = 200;
  std::string content_type = "text/plain";
  std::string body;
};

/// path, raw query string -> response. Called from the server's threads.
using HttpHandler = std::function<HttpResponse(const std::string& path, const std::string& query)>;

class HttpServer {
 public:
  explicit HttpServer(HttpHandler handler);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;
  /// Binds host:port (port 0 = any free port) and starts serving; returns the port.
  Result<int> start(const std::string& host, int port);
  void stop();

 private:
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  HttpHandler handler_;
};

}  // namespace mecanum::io
