// Planning micro-benchmarks on the shared benchmark scenes (docs/benchmarks.md).
#include <benchmark/benchmark.h>

#include <random>

#include "planning/kdtree.hpp"
#include "planning/planner.hpp"

using namespace mecanum;

namespace {

Scene bench_scene(const char* name) {
  auto s = load_scene(std::string(MECANUM_SOURCE_DIR) + "/bench/scenes/" + name + ".yaml");
  if (!s) throw std::runtime_error(s.error());
  // As in the OMPL comparison: no margin (the anchor was measured without
  // one), so the numbers stay comparable.
  Scene sc = *s;
  sc.safety_margin = 0;
  return sc;
}

void plan_bench(benchmark::State& state, const char* scene_name, const char* planner, bool smooth) {
  const Scene s = bench_scene(scene_name);
  const ConfigurationSpace cs(s);
  PlannerOptions o;
  o.planner = planner;
  o.smooth = smooth;
  o.allowance = 0;  // margin-0 paths graze obstacles by design
  std::uint64_t seed = 1;
  for (auto _ : state) {
    o.seed = seed++;
    auto r = plan({&cs, s.start.position(), s.goal.position()}, o);
    if (!r.ok()) state.SkipWithError("no path");
    benchmark::DoNotOptimize(r);
  }
}

/// The same through one PlanContext kept across iterations (what a service
/// that plans repeatedly sees: no allocation once the buffers have grown).
void plan_context_bench(benchmark::State& state, const char* scene_name, const char* planner,
                        bool smooth) {
  const Scene s = bench_scene(scene_name);
  const ConfigurationSpace cs(s);
  PlannerOptions o;
  o.planner = planner;
  o.smooth = smooth;
  o.allowance = 0;
  PlanContext ctx;
  PlanResult r;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    o.seed = seed++;
    ctx.plan({&cs, s.start.position(), s.goal.position()}, o, r);
    if (!r.ok()) state.SkipWithError("no path");
    benchmark::DoNotOptimize(r);
  }
}

BENCHMARK_CAPTURE(plan_context_bench, rrt_connect_lab, "ompl-lab", "rrt-connect", false);
BENCHMARK_CAPTURE(plan_context_bench, rrt_connect_smoothed_lab, "ompl-lab", "rrt-connect", true);
BENCHMARK_CAPTURE(plan_context_bench, visibility_clutter, "ompl-clutter", "visibility", false);

BENCHMARK_CAPTURE(plan_bench, visibility_lab, "ompl-lab", "visibility", false);
BENCHMARK_CAPTURE(plan_bench, visibility_clutter, "ompl-clutter", "visibility", false);
BENCHMARK_CAPTURE(plan_bench, visibility_narrow, "ompl-narrow", "visibility", false);
BENCHMARK_CAPTURE(plan_bench, rrt_connect_lab, "ompl-lab", "rrt-connect", false);
BENCHMARK_CAPTURE(plan_bench, rrt_connect_clutter, "ompl-clutter", "rrt-connect", false);
BENCHMARK_CAPTURE(plan_bench, rrt_connect_narrow, "ompl-narrow", "rrt-connect", false);
BENCHMARK_CAPTURE(plan_bench, rrt_connect_smoothed_clutter, "ompl-clutter", "rrt-connect", true);

void BM_KdTreeNearest(benchmark::State& state) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-2000, 2000);
  KdTree2 tree;
  for (int i = 0; i < state.range(0); ++i) tree.insert({u(rng), u(rng)});
  for (auto _ : state) benchmark::DoNotOptimize(tree.nearest({u(rng), u(rng)}));
}
BENCHMARK(BM_KdTreeNearest)->Arg(1000)->Arg(100000);

void BM_SegmentFreeClutter(benchmark::State& state) {
  const Scene s = bench_scene("ompl-clutter");
  const ConfigurationSpace cs(s);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> x(-2000, 2000), y(-1500, 1500), d(-150, 150);
  for (auto _ : state) {
    const Vec2 a{x(rng), y(rng)};
    benchmark::DoNotOptimize(cs.segment_free(a, a + Vec2{d(rng), d(rng)}));
  }
}
BENCHMARK(BM_SegmentFreeClutter);

}  // namespace
