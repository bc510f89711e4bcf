// mecanum fleet-sim --bench against a real mosquitto on a free loopback port, as a
// fleet controller would run it: every order the bench sends must be answered by a
// state (accepted: the state carries its orderId; rejected: an error references it),
// also when the vehicles stand so close that they block each other. The bench's own
// per-order log (--bench-log) is read back and judged here.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "mosquitto_broker.hpp"

namespace {

using mecanum::testing::MosquittoBroker;
using nlohmann::json;

struct BenchRun {
  int exit_code = -1;  ///< -1: killed at the time bound
  std::vector<json> orders;
};

/// Runs `mecanum fleet-sim ... --bench ROUNDS --bench-log LOG`, bounded by `seconds`; the bench
/// cancels an order not finished within `idle_timeout_s`.
BenchRun run_bench(int port, const std::string& scene, int vehicles, int rounds,
                   const std::string& version, const char* idle_timeout_s, double seconds) {
  const std::string log = fmt::format("/tmp/mecanum-fleet-bench-{}-{}.jsonl", getpid(), port);
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string url = fmt::format("mqtt://127.0.0.1:{}", port);
    const std::string n = std::to_string(vehicles), r = std::to_string(rounds);
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, STDOUT_FILENO);
    execl(MECANUM_BIN, MECANUM_BIN, "fleet-sim", "--scene", scene.c_str(), "--vehicles", n.c_str(),
          "--vda5050", url.c_str(), "--vda-version", version.c_str(), "--bench", r.c_str(),
          "--bench-log", log.c_str(), "--bench-idle-timeout", idle_timeout_s,
          static_cast<char*>(nullptr));
    _exit(127);
  }
  BenchRun run;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > end) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      std::remove(log.c_str());
      return run;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (WIFEXITED(status)) run.exit_code = WEXITSTATUS(status);
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);) run.orders.push_back(json::parse(line));
  std::remove(log.c_str());
  return run;
}

std::string scene_path(const std::string& name) {
  return std::string(MECANUM_SOURCE_DIR) + "/" + name + ".yaml";
}

/// Every order has an answer; a rejection names a VDA 5050 error type of `version`.
void expect_every_order_answered(const BenchRun& run, std::size_t expected, bool v3) {
  EXPECT_EQ(run.exit_code, 0) << "the bench says an order went unanswered (exit 5) or it failed";
  ASSERT_EQ(run.orders.size(), expected);
  for (const auto& o : run.orders) {
    EXPECT_NE(o["outcome"], "unanswered") << o.dump();
    EXPECT_LT(o["ms"].get<double>(), 5000.0) << o.dump();
    if (o["outcome"] == "rejected") {
      const std::string reason = o["reason"];
      const char* types[] = {"noRouteError", "orderUpdateError", "orderError", "validationError"};
      const char* types3[] = {"NODE_UNREACHABLE", "INVALID_ORDER", "VALIDATION_FAILURE"};
      bool typed = false;
      if (v3)
        for (const char* t : types3) typed = typed || reason.rfind(t, 0) == 0;
      else
        for (const char* t : types) typed = typed || reason.rfind(t, 0) == 0;
      EXPECT_TRUE(typed) << "a rejection names the version's error type: " << reason;
    }
  }
}

class FleetSimBench : public ::testing::TestWithParam<std::string> {};

TEST_P(FleetSimBench, VehiclesWithLanesOfTheirOwnAcceptEveryOrder) {
  MosquittoBroker broker;
  ASSERT_NE(broker.port(), 0) << broker.error();
  // 4 vehicles in the 18 x 12 m fleet hall: spread 3 m apart, nobody is in anybody's way.
  const BenchRun run =
      run_bench(broker.port(), scene_path("bench/scenes/fleet-hall"), 4, 4, GetParam(), "20", 100);
  expect_every_order_answered(run, 16, GetParam() == "3.0");
  for (const auto& o : run.orders) EXPECT_EQ(o["outcome"], "accepted") << o.dump();
}

TEST_P(FleetSimBench, VehiclesThatBlockEachOtherStillAnswerEveryOrder) {
  MosquittoBroker broker;
  ASSERT_NE(broker.port(), 0) << broker.error();
  // A hall with room for three vehicles only at the closest spacing (200 mm apart, one row):
  // their sonars see each other, so a drive towards a neighbour is refused (its goal lies in
  // the detected neighbour) or blocked (then the bench cancels it). Every order is answered.
  const std::string scene = fmt::format("/tmp/mecanum-fleet-crowded-{}.yaml", getpid());
  {
    std::ofstream f(scene);
    f << "name: crowded\n"
         "workspace: {xmin: 0, xmax: 2250, ymin: 0, ymax: 750}\n"
         "vehicle_radius: 275\nsafety_margin: 50\nobstacles: []\n"
         "start: {x: 375, y: 375, phi: 0}\ngoal: {x: 1875, y: 375, phi: 0}\n";
  }
  const BenchRun run = run_bench(broker.port(), scene, 3, 4, GetParam(), "2", 100);
  std::remove(scene.c_str());
  expect_every_order_answered(run, 12, GetParam() == "3.0");
}

INSTANTIATE_TEST_SUITE_P(Versions, FleetSimBench, ::testing::Values("2.1", "3.0"),
                         [](const auto& i) { return i.param == "2.1" ? "v2_1" : "v3_0"; });

}  // namespace
