#pragma once
// The HTTP server of the host programs (sim-world's tracker API, the vehicle
// service's control API) on cpp-httplib: routes by method and exact path or
// path prefix, JSON error bodies, server-sent event streams (io/event_stream),
// and limits so that many clients at once cannot delay a control request.
//
// How it stays responsive: cpp-httplib serves each connection on one worker
// for the connection's whole life, so every open event stream, idle keep-alive
// connection and half-sent request holds a worker. The workers here come from
// a pool that grows on demand up to max_connections and shrinks when idle
// (io/worker_pool), every wait on a client is bounded (io/http_connection), and
// TCP_NODELAY is set on every accepted socket (without it, a response written
// as headers + body waits ~40 ms for the client's delayed ACK).
//
// The limits (HttpServerOptions, defaults):
//   max_connections     256      connections served at once (one worker each);
//                                one more is answered 503 {"error": ...} and closed
//   keep_alive_timeout  5 s      idle time before a request (also a new connection's
//                                first one); then the connection is closed
//   keep_alive_max      1000     requests per connection; the last says Connection: close
//   read_timeout        5 s      whole request (line, headers, body) from its first
//                                byte: slower clients ("slowloris") get 408 and are closed
//   write_timeout       5 s      without progress while sending; then the connection
//                                is closed (a client that stops reading)
//   max_header_bytes    16 KiB   request line + headers -> 431
//   max_path_bytes      2048     decoded path -> 414 (request lines over 8192 bytes:
//                                414 from cpp-httplib)
//   max_body_bytes      64 KiB   request body -> 413 (declared length checked before
//                                reading; chunked bodies counted while reading)
//   listen_backlog      128      pending connections (cpp-httplib's own is 5)
//   worker_idle_timeout 10 s     an idle worker ends after this (the pool shrinks)
//   event streams       64       per route (EventStreamOptions::max_streams) -> 503
// Other refusals, all with {"error": "..."}: 400 malformed request, GET with a
// body, two Content-Lengths; 404 no route; 405 wrong method (with Allow); 411
// POST/PUT without a length; 500 handler exception; 501 unknown method or
// transfer coding. A refused request whose body was not read closes the
// connection.
//
// Handlers run on the server's workers, concurrently; they must not block for
// long (stop() waits for running handlers) and must not call stop().

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/result.hpp"
#include "io/event_stream.hpp"

namespace mecanum::io {

enum class HttpMethod { get, post, put, del };  ///< HEAD is served as GET without the body
[[nodiscard]] std::string_view to_string(HttpMethod m);

struct HttpRequest {
  HttpMethod method = HttpMethod::get;
  std::string path;   ///< percent-decoded, without the query
  std::string query;  ///< raw text after '?' (2dTracker queries are not key=value lists)
  std::vector<std::pair<std::string, std::string>> headers;  ///< as received
  std::string body;                                          ///< at most max_body_bytes
  std::string remote_addr;
  /// The first value of header `name` (case-insensitive), empty when absent.
  [[nodiscard]] std::string header(std::string_view name) const;
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "text/plain";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers{};  ///< extra ones (Cache-Control, ...)
  [[nodiscard]] static HttpResponse json(int status, std::string body);
  /// {"error": message} with `status` (message escaped as a JSON string).
  [[nodiscard]] static HttpResponse error(int status, std::string_view message);
};

/// path, raw query string -> response (the GET-only interface sim-world uses).
using HttpHandler = std::function<HttpResponse(const std::string& path, const std::string& query)>;
/// Called from the server's workers, concurrently. An exception becomes a 500.
using RouteHandler = std::function<HttpResponse(const HttpRequest& request)>;

struct HttpServerOptions {
  std::size_t max_connections = 256;
  std::chrono::milliseconds keep_alive_timeout{5000};
  std::size_t keep_alive_max = 1000;
  std::chrono::milliseconds read_timeout{5000};
  std::chrono::milliseconds write_timeout{5000};
  std::size_t max_header_bytes = 16 * 1024;
  std::size_t max_path_bytes = 2048;
  std::size_t max_body_bytes = 64 * 1024;
  int listen_backlog = 128;
  std::chrono::milliseconds worker_idle_timeout{10000};
};

struct HttpServerStats {
  std::size_t connections = 0;  ///< being served now
  std::size_t threads = 0;      ///< live workers
  std::uint64_t accepted = 0;   ///< connections since start
  std::uint64_t rejected = 0;   ///< of those, answered 503 because max_connections were open
};

class HttpServer {
 public:
  explicit HttpServer(HttpServerOptions options = {});
  /// Every GET (any path) goes to `handler`; other methods get 405.
  explicit HttpServer(HttpHandler handler, HttpServerOptions options = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// `path` exactly (a later registration of the same method and path replaces
  /// the earlier one). May be called before or after start().
  void route(HttpMethod method, const std::string& path, RouteHandler handler);
  /// Paths starting with `prefix` ("" matches every path) without an exact
  /// route; the longest matching prefix wins.
  void route_prefix(HttpMethod method, const std::string& prefix, RouteHandler handler);
  /// GET `path` opens a text/event-stream on the returned hub; publish() on it.
  std::shared_ptr<EventStream> event_stream(const std::string& path,
                                            EventStreamOptions options = {});

  /// Binds host:port (port 0 = any free port) and starts serving; returns the port.
  Result<int> start(const std::string& host, int port);
  /// Ends event streams, drops idle and half-sent connections, waits for
  /// running handlers; returns promptly (bounded by the handlers). Idempotent.
  void stop();

  [[nodiscard]] HttpServerStats stats() const;
  [[nodiscard]] const HttpServerOptions& options() const;

 private:
  struct Impl;  // the cpp-httplib glue: keeps httplib.h out of this header
  std::unique_ptr<Impl> impl_;
};

}  // namespace mecanum::io
