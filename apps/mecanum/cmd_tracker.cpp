// mecanum tracker: check the tracker set-up (markers, bodies, cameras, calibration, one body).
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
#include "io/tracker_client.hpp"

namespace mecanum::cli {
namespace {

struct TrackerCli {
  std::string url = "http://127.0.0.1:1201", what, arg;
  int timeout_ms = 500;
};

int run_tracker(const TrackerCli& o) {
  if (o.timeout_ms <= 0) throw UsageError("--timeout must be > 0 ms");
  auto c = io::TrackerClient::connect(o.url, std::chrono::milliseconds(o.timeout_ms));
  if (!c) throw UsageError(c.error());
  auto client = std::move(c).take();
  std::string target;
  if (o.what == "markers")
    target = "/data?markers";
  else if (o.what == "bodies")
    target = "/data?bodies";
  else if (o.what == "cameras")
    target = "/cameras";
  else if (o.what == "calibrate")
    target = "/data?homography=-1";
  else if (o.what == "homography")
    target = "/data?homography=-2";
  else if (o.what == "body") {
    if (o.arg.empty())
      throw UsageError("body needs DIST or DIST$TOL, e.g. mecanum tracker body 53$5");
    const auto dollar = o.arg.find('$');
    const auto dist = parse_numbers(o.arg.substr(0, dollar), 1, "DIST")[0];
    const double tol =
        dollar == std::string::npos ? 0 : parse_numbers(o.arg.substr(dollar + 1), 1, "TOL")[0];
    const auto b = client->body(dist, tol);
    if (!b) {
      std::fprintf(stderr, "mecanum tracker: %s\n", b.error().c_str());
      return 1;
    }
    fmt::print(
        "body: x {:.1f} mm, y {:.1f} mm, phi {:.4f} rad, marker distance {:.1f} mm ({:.1f} ms)\n",
        b->pose.x, b->pose.y, b->pose.phi, b->dist, b->round_trip_ms);
    return 0;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto j = client->get_json(target);
  if (!j) {
    std::fprintf(stderr, "mecanum tracker: %s\n", j.error().c_str());
    return 1;
  }
  fmt::print(
      "{}\n({:.1f} ms)\n", j->dump(2),
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  return 0;
}

}  // namespace

Command add_tracker(CLI::App& parent) {
  auto o = std::make_shared<TrackerCli>();
  auto* app = parent.add_subcommand(
      "tracker",
      "Query the 2dTracker: markers, bodies, cameras, calibrate, homography, body DIST[$TOL]");
  app->add_option("what", o->what, "what to ask")
      ->required()
      ->check(CLI::IsMember({"markers", "bodies", "cameras", "calibrate", "homography", "body"}));
  app->add_option("arg", o->arg, "for body: DIST or DIST$TOL in mm");
  app->add_option("--url", o->url, "tracker base URL")->capture_default_str();
  app->add_option("--timeout", o->timeout_ms, "request timeout, ms")->capture_default_str();
  return {app, [o] { return run_tracker(*o); }};
}

}  // namespace mecanum::cli
