#include "io/http_server.hpp"

#include <httplib.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <strings.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <future>
#include <map>
#include <optional>
#include <shared_mutex>
#include <thread>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "io/http_connection.hpp"
#include "io/worker_pool.hpp"

namespace mecanum::io {

namespace {

using detail::Connection;

// The connection the current worker serves: cpp-httplib's pre-routing and
// error handlers see only the request, but must tell the connection to close
// or learn why a request could not be read.
thread_local Connection* t_connection = nullptr;
// Set while the accepting thread runs a connection task itself because all
// workers are busy: the task then only answers 503 and closes.
thread_local bool t_refuse = false;

// A JSON string of any bytes: paths and messages may hold invalid UTF-8, which
// nlohmann::json would otherwise refuse with an exception.
std::string json_string(std::string_view s) {
  return nlohmann::json(std::string(s))
      .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string error_json(std::string_view message) {
  return "{\"error\": " + json_string(message) + "}\n";
}

// Echoed client input is shortened: an error message must stay small.
std::string clip(std::string_view s) {
  return s.size() <= 120 ? std::string(s) : std::string(s.substr(0, 120)) + "...";
}

std::string kib(std::size_t bytes) {
  return bytes % 1024 == 0 ? fmt::format("{} KiB", bytes / 1024) : fmt::format("{} bytes", bytes);
}

constexpr std::size_t method_index(HttpMethod m) {
  return static_cast<std::size_t>(m);
}
constexpr std::array<HttpMethod, 4> kMethods = {HttpMethod::get, HttpMethod::post, HttpMethod::put,
                                                HttpMethod::del};

std::optional<HttpMethod> parse_method(const std::string& m) {
  if (m == "GET" || m == "HEAD") return HttpMethod::get;
  if (m == "POST") return HttpMethod::post;
  if (m == "PUT") return HttpMethod::put;
  if (m == "DELETE") return HttpMethod::del;
  return std::nullopt;
}

void set_json(httplib::Response& res, int status, std::string_view message) {
  res.status = status;
  res.set_content(error_json(message), "application/json");
}

}  // namespace

using Handlers = std::array<RouteHandler, 4>;  // by method_index

struct HttpServer::Impl {
  class Core;
  class Queue;

  explicit Impl(HttpServerOptions o);
  ~Impl();

  httplib::Server::HandlerResponse pre_route(const httplib::Request& req, httplib::Response& res);
  void dispatch(const httplib::Request& req, httplib::Response& res);
  void serve_events(const std::shared_ptr<EventStream>& hub, httplib::Response& res);
  httplib::Server::HandlerResponse on_error(const httplib::Request& req, httplib::Response& res);
  bool serve_connection(socket_t sock);

  const HttpServerOptions options;
  const detail::ConnectionLimits limits;
  WorkerPool pool;
  std::unique_ptr<Core> server;
  int wake_fd = -1;  // readable once stop() begins: every wait on a client ends
  std::atomic<bool> stopping{false};
  bool started = false;
  std::thread thread;
  std::promise<void> running;

  mutable std::shared_mutex routes_mutex;
  std::unordered_map<std::string, Handlers> exact;
  std::map<std::string, Handlers, std::greater<>> prefixes;  // longest first among a prefix chain
  std::unordered_map<std::string, std::shared_ptr<EventStream>> streams;

  std::atomic<std::size_t> connections{0};
  std::atomic<std::uint64_t> accepted{0}, rejected{0};
};

// cpp-httplib's server with its per-connection loop replaced (the library's
// loop waits in 10 ms polls, knows no request deadline and ignores stop() while
// a connection idles); request parsing and responses stay the library's.
class HttpServer::Impl::Core final : public httplib::Server {
 public:
  explicit Core(Impl& impl) : impl_(impl) {}
  bool serve(Connection& c, bool last, bool& closed) {
    return process_request(c, last, closed, nullptr);
  }
  void set_backlog(int backlog) {
    // cpp-httplib listens with a backlog of 5: a burst of browsers would see
    // dropped SYNs (retried after 1 s). listen() again only resizes the queue.
    if (svr_sock_ != INVALID_SOCKET) ::listen(svr_sock_, backlog);
  }

 private:
  bool process_and_close_socket(socket_t sock) override { return impl_.serve_connection(sock); }
  Impl& impl_;
};

// Feeds accepted connections to the growing pool; when all max_connections
// workers are busy the accepting thread answers 503 itself without waiting.
class HttpServer::Impl::Queue final : public httplib::TaskQueue {
 public:
  explicit Queue(WorkerPool& pool) : pool_(pool) {}
  void enqueue(std::function<void()> fn) override {
    if (pool_.try_run(fn)) return;
    t_refuse = true;
    fn();
    t_refuse = false;
  }
  void shutdown() override { pool_.shutdown(); }

 private:
  WorkerPool& pool_;
};

HttpServer::Impl::Impl(HttpServerOptions o)
    : options(o),
      limits{o.read_timeout, o.write_timeout, o.max_header_bytes, o.max_body_bytes},
      pool(o.max_connections, o.worker_idle_timeout),
      server(std::make_unique<Core>(*this)),
      wake_fd(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {
  auto handler = [this](const httplib::Request& req, httplib::Response& res) {
    dispatch(req, res);
  };
  // One catch-all per method: routing is done in dispatch() by exact lookup.
  // The regex runs on paths of at most max_path_bytes (pre_route refuses longer).
  server->Get(".*", handler);
  server->Post(".*", handler);
  server->Put(".*", handler);
  server->Delete(".*", handler);
  server->Patch(".*", handler);
  server->Options(".*", handler);
  server->set_pre_routing_handler(
      [this](const httplib::Request& req, httplib::Response& res) { return pre_route(req, res); });
  server->set_error_handler(httplib::Server::HandlerWithResponse(
      [this](const httplib::Request& req, httplib::Response& res) { return on_error(req, res); }));
  server->set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "unknown exception";
        try {
          if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          what = e.what();
        } catch (...) {
        }
        set_json(res, 500, "internal error: " + clip(what));
        if (t_connection) t_connection->close_after_response();
      });
  const auto seconds = [](std::chrono::milliseconds ms) {
    return static_cast<time_t>(std::max<long long>(1, (ms.count() + 999) / 1000));
  };
  // What cpp-httplib still uses of these: the Keep-Alive header it sends and
  // the socket timeouts it sets (every wait is bounded by Connection anyway).
  server->set_keep_alive_timeout(seconds(o.keep_alive_timeout));
  server->set_keep_alive_max_count(std::max<std::size_t>(1, o.keep_alive_max));
  server->set_read_timeout(o.read_timeout);
  server->set_write_timeout(o.write_timeout);
  server->set_payload_max_length(o.max_body_bytes);
  server->set_tcp_nodelay(true);
  server->new_task_queue = [this] {
    running.set_value();  // the accept loop runs: stop() now reaches it
    return new Queue(pool);
  };
}

HttpServer::Impl::~Impl() {
  if (wake_fd >= 0) ::close(wake_fd);
}

bool HttpServer::Impl::serve_connection(socket_t sock) {
  ++accepted;
  const int one = 1;
  ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  Connection c(sock, wake_fd, limits);
  if (t_refuse) {
    ++rejected;
    c.write_raw_response(
        503, error_json(fmt::format("server busy: {} connections open", options.max_connections)));
    c.close_now();
    return false;
  }
  ++connections;
  t_connection = &c;
  try {
    std::size_t left = std::max<std::size_t>(1, options.keep_alive_max);
    while (left > 0 && !stopping && c.wait_for_request(options.keep_alive_timeout)) {
      c.begin_request();
      bool closed = false;
      const bool ok = server->serve(c, left == 1, closed);
      if (!ok && c.written() == 0) {
        // cpp-httplib gives up silently when the request line cannot be read.
        if (c.failure() == Connection::Failure::timeout)
          c.write_raw_response(408, error_json(fmt::format("request not complete within {} ms",
                                                           options.read_timeout.count())));
        if (c.failure() == Connection::Failure::header_too_large)
          c.write_raw_response(
              431, error_json("request line and headers exceed " + kib(options.max_header_bytes)));
      }
      if (!ok || closed || c.must_close()) break;
      --left;
    }
  } catch (...) {
    // Never let a connection end the process; it is closed below.
  }
  t_connection = nullptr;
  if (c.must_close() && !stopping)
    c.close_lingering();
  else
    c.close_now();
  --connections;
  return true;
}

httplib::Server::HandlerResponse HttpServer::Impl::pre_route(const httplib::Request& req,
                                                             httplib::Response& res) {
  using R = httplib::Server::HandlerResponse;
  // Everything refused here is refused before the body is read: the
  // connection closes after the answer.
  const auto refuse = [&](int status, std::string_view message) {
    set_json(res, status, message);
    res.set_header("Connection", "close");
    if (t_connection) t_connection->close_after_response();
    return R::Handled;
  };
  const std::string& m = req.method;
  const bool bodiless = m == "GET" || m == "HEAD" || m == "OPTIONS";
  if (!bodiless && m != "POST" && m != "PUT" && m != "DELETE" && m != "PATCH")
    return refuse(501, "method " + clip(m) + " is not supported");
  const std::string te = req.get_header_value("Transfer-Encoding");
  const bool chunked = !te.empty();
  if (chunked && strcasecmp(te.c_str(), "chunked") != 0)
    return refuse(501, "Transfer-Encoding " + clip(te) + " is not supported (only chunked)");
  std::uint64_t length = 0;
  if (req.has_header("Content-Length")) {
    if (req.get_header_value_count("Content-Length") > 1)
      return refuse(400, "more than one Content-Length");
    if (chunked) return refuse(400, "both Content-Length and Transfer-Encoding");
    const std::string v = req.get_header_value("Content-Length");
    if (v.empty() || v.size() > 18 ||
        !std::all_of(v.begin(), v.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return refuse(400, "bad Content-Length: " + clip(v));
    length = std::stoull(v);
    if (length > options.max_body_bytes)
      return refuse(413, fmt::format("request body of {} bytes exceeds the limit of {}", length,
                                     kib(options.max_body_bytes)));
  } else if (!chunked && !bodiless && m != "DELETE") {
    return refuse(411, m + " needs a Content-Length");
  }
  if (bodiless && (chunked || length > 0)) return refuse(400, m + " requests take no body");
  if (req.path.size() > options.max_path_bytes)
    return refuse(414, fmt::format("path exceeds {} bytes", options.max_path_bytes));
  return R::Unhandled;
}

httplib::Server::HandlerResponse HttpServer::Impl::on_error(const httplib::Request& req,
                                                            httplib::Response& res) {
  using R = httplib::Server::HandlerResponse;
  using F = Connection::Failure;
  const F failure = t_connection ? t_connection->failure() : F::none;
  if (failure == F::timeout) {
    set_json(res, 408,
             fmt::format("request not complete within {} ms", options.read_timeout.count()));
  } else if (failure == F::header_too_large) {
    set_json(res, 431, "request line and headers exceed " + kib(options.max_header_bytes));
  } else if (failure == F::body_too_large) {
    set_json(res, 413, "request body exceeds " + kib(options.max_body_bytes));
  } else if (!res.body.empty()) {
    return R::Unhandled;  // a handler's own error answer
  } else {
    switch (res.status) {
      case 400:
        set_json(res, 400, "malformed request");
        break;
      case 404:
        set_json(res, 404, "no route for " + clip(req.path));
        break;
      case 413:
        set_json(res, 413, "request body exceeds " + kib(options.max_body_bytes));
        break;
      case 414:
        set_json(res, 414, "request line exceeds 8192 bytes");
        break;
      case 416:
        set_json(res, 416, "bad Range header");
        break;
      default:
        set_json(res, res.status, fmt::format("HTTP {}", res.status));
        break;
    }
    // The library's own refusals leave the stream in an unknown state.
    if (res.status == 400 && t_connection) t_connection->close_after_response();
  }
  return R::Handled;
}

void HttpServer::Impl::dispatch(const httplib::Request& req, httplib::Response& res) {
  const std::optional<HttpMethod> method = parse_method(req.method);
  RouteHandler handler;
  std::shared_ptr<EventStream> hub;
  std::string allowed;  // methods the path has, for 405
  {
    std::shared_lock<std::shared_mutex> lock(routes_mutex);
    const auto add_allowed = [&](const Handlers& h) {
      for (HttpMethod m : kMethods)
        if (h[method_index(m)] && allowed.find(to_string(m)) == std::string::npos) {
          if (!allowed.empty()) allowed += ", ";
          allowed += to_string(m);
          if (m == HttpMethod::get) allowed += ", HEAD";
        }
    };
    if (auto s = streams.find(req.path); s != streams.end()) {
      if (method == HttpMethod::get) hub = s->second;
      allowed = "GET, HEAD";
    } else if (auto e = exact.find(req.path); e != exact.end()) {
      if (method) handler = e->second[method_index(*method)];
      add_allowed(e->second);
    }
    if (!hub && !handler) {
      // Longest prefix first: the map is ordered by std::greater, so a longer
      // path sorts before each of its prefixes.
      for (const auto& [prefix, h] : prefixes) {
        if (req.path.compare(0, prefix.size(), prefix) != 0) continue;
        if (method && !handler) handler = h[method_index(*method)];
        add_allowed(h);
        if (handler) break;
      }
    }
  }
  if (hub) return serve_events(hub, res);
  if (!handler) {
    if (allowed.empty()) return set_json(res, 404, "no route for " + clip(req.path));
    res.set_header("Allow", allowed);
    return set_json(res, 405,
                    fmt::format("method {} not allowed on {} (allowed: {})", clip(req.method),
                                clip(req.path), allowed));
  }

  HttpRequest request;
  request.method = *method;
  request.path = req.path;
  if (const auto q = req.target.find('?'); q != std::string::npos)
    request.query = req.target.substr(q + 1);
  for (const auto& [k, v] : req.headers)
    if (k != "REMOTE_ADDR" && k != "REMOTE_PORT" && k != "LOCAL_ADDR" && k != "LOCAL_PORT")
      request.headers.emplace_back(k, v);
  request.body = req.body;
  request.remote_addr = req.remote_addr;

  HttpResponse r;
  try {
    r = handler(request);
  } catch (const std::exception& e) {
    r = HttpResponse::error(500, "internal error: " + clip(e.what()));
  } catch (...) {
    r = HttpResponse::error(500, "internal error: unknown exception");
  }
  if (r.status < 200 || r.status > 599)
    r = HttpResponse::error(500, fmt::format("handler answered invalid status {}", r.status));
  res.status = r.status;
  for (const auto& [k, v] : r.headers) res.set_header(k, v);
  res.set_content(r.body, r.content_type.empty() ? "text/plain" : r.content_type.c_str());
}

void HttpServer::Impl::serve_events(const std::shared_ptr<EventStream>& hub,
                                    httplib::Response& res) {
  // The slot refers to its hub: members are destroyed in reverse order, so the
  // slot goes first (closure captures have no defined order).
  struct Stream {
    std::shared_ptr<EventStream> hub;
    std::unique_ptr<EventStream::Slot> slot;
  };
  auto stream = std::make_shared<Stream>(Stream{hub, hub->acquire()});
  if (!stream->slot) {
    if (stopping) return set_json(res, 503, "server is stopping");
    return set_json(res, 503,
                    fmt::format("too many event streams: {} open", hub->options().max_streams));
  }
  res.status = 200;
  res.set_header("Cache-Control", "no-cache");
  // The stream lives in the provider, which lives in the response: the place
  // is released however the response ends (also for HEAD, where nothing is sent).
  res.set_chunked_content_provider(
      "text/event-stream", [stream](std::size_t, httplib::DataSink& sink) {
        const bool hub_closed = stream->hub->serve(
            *stream->slot, [&sink](std::string_view d) { return sink.write(d.data(), d.size()); });
        if (!hub_closed) return false;  // the client is gone
        sink.done();
        return true;
      });
}

std::string_view to_string(HttpMethod m) {
  switch (m) {
    case HttpMethod::get:
      return "GET";
    case HttpMethod::post:
      return "POST";
    case HttpMethod::put:
      return "PUT";
    case HttpMethod::del:
      return "DELETE";
  }
  return "?";
}

std::string HttpRequest::header(std::string_view name) const {
  for (const auto& [k, v] : headers)
    if (k.size() == name.size() && strncasecmp(k.data(), name.data(), k.size()) == 0) return v;
  return {};
}

HttpResponse HttpResponse::json(int status, std::string body) {
  return {status, "application/json", std::move(body), {}};
}

HttpResponse HttpResponse::error(int status, std::string_view message) {
  return {status, "application/json", error_json(message), {}};
}

HttpServer::HttpServer(HttpServerOptions options) : impl_(std::make_unique<Impl>(options)) {}

HttpServer::HttpServer(HttpHandler handler, HttpServerOptions options) : HttpServer(options) {
  route_prefix(HttpMethod::get, "",
               [h = std::move(handler)](const HttpRequest& r) { return h(r.path, r.query); });
}

HttpServer::~HttpServer() {
  stop();
}

void HttpServer::route(HttpMethod method, const std::string& path, RouteHandler handler) {
  std::unique_lock<std::shared_mutex> lock(impl_->routes_mutex);
  impl_->exact[path][method_index(method)] = std::move(handler);
}

void HttpServer::route_prefix(HttpMethod method, const std::string& prefix, RouteHandler handler) {
  std::unique_lock<std::shared_mutex> lock(impl_->routes_mutex);
  impl_->prefixes[prefix][method_index(method)] = std::move(handler);
}

std::shared_ptr<EventStream> HttpServer::event_stream(const std::string& path,
                                                      EventStreamOptions options) {
  auto hub = std::make_shared<EventStream>(options);
  if (impl_->stopping) hub->close();
  std::unique_lock<std::shared_mutex> lock(impl_->routes_mutex);
  impl_->streams[path] = hub;
  return hub;
}

Result<int> HttpServer::start(const std::string& host, int port) {
  Impl& s = *impl_;
  if (s.started) return Result<int>::fail("the server was already started");
  if (s.wake_fd < 0) return Result<int>::fail("cannot create the server's wake-up descriptor");
  const int bound = port == 0 ? s.server->bind_to_any_port(host.c_str())
                              : (s.server->bind_to_port(host.c_str(), port) ? port : -1);
  if (bound < 0)
    return Result<int>::fail(fmt::format("cannot listen on {}:{} (in use?)", host, port));
  s.server->set_backlog(s.options.listen_backlog);
  s.started = true;
  std::future<void> running = s.running.get_future();
  s.thread = std::thread([&s] { s.server->listen_after_bind(); });
  // bind_to_port already listens: connections queue until the thread accepts
  // them. Waiting for the accept loop makes a following stop() reach it.
  if (running.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
    stop();
    return Result<int>::fail("the server thread did not start");
  }
  return Result<int>::ok(bound);
}

void HttpServer::stop() {
  Impl& s = *impl_;
  if (s.stopping.exchange(true) || !s.started) return;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(s.wake_fd, &one, sizeof one);
  {
    std::shared_lock<std::shared_mutex> lock(s.routes_mutex);
    for (auto& [path, hub] : s.streams) hub->close();
  }
  s.server->stop();                          // closes the listening socket: the accept loop ends
  if (s.thread.joinable()) s.thread.join();  // after the pool joined every worker
}

HttpServerStats HttpServer::stats() const {
  return {impl_->connections.load(), impl_->pool.threads(), impl_->accepted.load(),
          impl_->rejected.load()};
}

const HttpServerOptions& HttpServer::options() const {
  return impl_->options;
}

}  // namespace mecanum::io
