// Lockstep simulation speed: simulated seconds per wall second (docs/benchmarks.md).
#include <benchmark/benchmark.h>

#include "sim/lockstep_world.hpp"

using namespace mecanum;

namespace {

void BM_LockstepTenSimulatedSeconds(benchmark::State& state) {
  Scene s;
  s.workspace = {-5000, 5000, -5000, 5000};
  s.vehicle_radius = 275;
  s.obstacles = {CircleObstacle{{3000, 3000}, 200}};
  sim::WorldConfig cfg;  // default noise, latency and slip
  for (auto _ : state) {
    sim::LockstepWorld w(s, cfg);
    for (int k = 0; k < 1000; ++k) {  // a host command every 10 ms, as the control loop sends
      w.host_write("V 150 50 0.2\n");
      w.advance(0.01);
      benchmark::DoNotOptimize(w.tracker());
      benchmark::DoNotOptimize(w.host_read());
    }
  }
  // 10 simulated seconds per iteration: the real-time factor is 10 s / time per iteration.
  state.counters["realtime_factor"] = benchmark::Counter(
      10.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LockstepTenSimulatedSeconds)->Unit(benchmark::kMillisecond);

}  // namespace
