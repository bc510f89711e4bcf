// Trajectory generation benchmarks (docs/benchmarks.md has the numbers and the command).
#include <benchmark/benchmark.h>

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
