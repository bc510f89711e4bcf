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

void BM_PointToPoint(benchmark::State& state) {
  const auto reqs = random_ptp(state.range(0) != 0);
  std::size_t i = 0;
  for (auto _ : state) {
    auto tr = plan_trajectory(reqs[i++ % reqs.size()]);
    benchmark::DoNotOptimize(tr);
  }
}
BENCHMARK(BM_PointToPoint)->Arg(0)->Arg(1)->ArgName("jerk");

void BM_TenViaPoints(benchmark::State& state) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> pos(-3000, 3000);
  std::vector<TrajectoryRequest> reqs;
  for (int i = 0; i < 64; ++i) {
    TrajectoryRequest r{{pos(rng), pos(rng), 0}, {}, {pos(rng), pos(rng), 1}, {}};
    for (int k = 0; k < 10; ++k) r.via.push_back({pos(rng), pos(rng)});
    r.limits.jerk = state.range(0) ? Limits::kDefaultJerk : 0.0;
    reqs.push_back(r);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    auto tr = plan_trajectory(reqs[i++ % reqs.size()]);
    benchmark::DoNotOptimize(tr);
  }
}
BENCHMARK(BM_TenViaPoints)->Arg(0)->Arg(1)->ArgName("jerk");

void BM_SamplePointToPoint(benchmark::State& state) {
  auto req = random_ptp(state.range(0) != 0, 1)[0];
  const auto tr = plan_trajectory(req);
  const double T = tr->duration();
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tr->at(t));
    t += T * 0.000731;
    if (t > T) t -= T;
  }
}
BENCHMARK(BM_SamplePointToPoint)->Arg(0)->Arg(1)->ArgName("jerk");

void BM_SampleTenViaPoints(benchmark::State& state) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> pos(-3000, 3000);
  TrajectoryRequest r{{pos(rng), pos(rng), 0}, {}, {pos(rng), pos(rng), 1}, {}};
  for (int k = 0; k < 10; ++k) r.via.push_back({pos(rng), pos(rng)});
  const auto tr = plan_trajectory(r);
  const double T = tr->duration();
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tr->at(t));
    t += T * 0.000731;
    if (t > T) t -= T;
  }
}
BENCHMARK(BM_SampleTenViaPoints);

}  // namespace

namespace {
void BM_ProfileAt(benchmark::State& state) {
  const auto p = mecanum::rest_to_rest(1234.0, {200, 150, 0});
  const double T = p.duration();
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.at(t));
    t += T * 0.000731;
    if (t > T) t -= T;
  }
}
BENCHMARK(BM_ProfileAt);
}  // namespace
