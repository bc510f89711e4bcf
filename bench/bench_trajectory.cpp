// Trajectory generation benchmarks (docs/benchmarks.md has the numbers and the command).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "trajectory/profile1d.hpp"
#include "trajectory/trajectory.hpp"

using namespace mecanum;

namespace {

std::vector<TrajectoryRequest> random_ptp(bool jerk, int n = 1024) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> pos(-3000, 3000), ang(-3, 3);
  std::vector<TrajectoryRequest> out;
  for (int i = 0; i < n; ++i) {
    TrajectoryRequest r{{pos(rng), pos(rng), ang(rng)}, {}, {pos(rng), pos(rng), ang(rng)}, {}};
    if (jerk) r.limits.jerk = Limits::kDefaultJerk;
    out.push_back(r);
  }
  return out;
}

std::vector<TrajectoryRequest> random_via(bool jerk, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(-3000, 3000);
  std::vector<TrajectoryRequest> reqs;
  for (int i = 0; i < n; ++i) {
    TrajectoryRequest r{{pos(rng), pos(rng), 0}, {}, {pos(rng), pos(rng), 1}, {}};
    for (int k = 0; k < 10; ++k) r.via.push_back({pos(rng), pos(rng)});
    r.limits.jerk = jerk ? Limits::kDefaultJerk : 0.0;
    reqs.push_back(r);
  }
  return reqs;
}

/// Point to point from random moving states (speed up to the limit in any
/// direction, turning up to the limit): what the vehicle service plans when
/// a new mission arrives while driving.
std::vector<TrajectoryRequest> random_online(bool jerk, int n = 1024) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-3000, 3000), ang(-3, 3), u(0, 1);
  std::vector<TrajectoryRequest> out = random_ptp(jerk, n);
  for (auto& r : out) {
    const double dir = ang(rng), w = r.limits.v * u(rng);
    r.initial_velocity = {w * std::cos(dir), w * std::sin(dir), r.limits.omega * (2 * u(rng) - 1)};
  }
  return out;
}

/// Times plan_trajectory over the requests, round robin.
void plan_loop(benchmark::State& state, const std::vector<TrajectoryRequest>& reqs) {
  std::size_t i = 0;
  for (auto _ : state) {
    auto tr = plan_trajectory(reqs[i++ % reqs.size()]);
    benchmark::DoNotOptimize(tr);
  }
}

/// Times sampling `at(t)` of anything with duration() and at(), walking through [0, T].
template <typename Motion>
void sample_loop(benchmark::State& state, const Motion& m) {
  const double T = m.duration();
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.at(t));
    t += T * 0.000731;
    if (t > T) t -= T;
  }
}

void BM_PointToPoint(benchmark::State& state) {
  plan_loop(state, random_ptp(state.range(0) != 0));
}
BENCHMARK(BM_PointToPoint)->Arg(0)->Arg(1)->ArgName("jerk");

void BM_OnlinePointToPoint(benchmark::State& state) {
  plan_loop(state, random_online(state.range(0) != 0));
}
BENCHMARK(BM_OnlinePointToPoint)->Arg(0)->Arg(1)->ArgName("jerk");

void BM_StopAt(benchmark::State& state) {
  const auto reqs = random_online(false, 64);
  std::vector<Trajectory> trs;
  for (const auto& r : reqs) trs.push_back(*plan_trajectory(r));
  std::size_t i = 0;
  for (auto _ : state) {
    const Trajectory& tr = trs[i++ % trs.size()];
    benchmark::DoNotOptimize(tr.stop_at(0.37 * tr.duration()));
  }
}
BENCHMARK(BM_StopAt);

void BM_TenViaPoints(benchmark::State& state) {
  plan_loop(state, random_via(state.range(0) != 0, 64, 2));
}
BENCHMARK(BM_TenViaPoints)->Arg(0)->Arg(1)->ArgName("jerk");

void BM_SamplePointToPoint(benchmark::State& state) {
  sample_loop(state, *plan_trajectory(random_ptp(state.range(0) != 0, 1)[0]));
}
BENCHMARK(BM_SamplePointToPoint)->Arg(0)->Arg(1)->ArgName("jerk");

void BM_SampleTenViaPoints(benchmark::State& state) {
  sample_loop(state, *plan_trajectory(random_via(false, 1, 3)[0]));
}
BENCHMARK(BM_SampleTenViaPoints);

void BM_ProfileAt(benchmark::State& state) {
  sample_loop(state, rest_to_rest(1234.0, {200, 150, 0}));
}
BENCHMARK(BM_ProfileAt);

}  // namespace
