// Repeated solves through one PlanContext allocate nothing once its buffers
// have grown (issue 15), and a caller's termination condition cancels a
// search. The allocation counter replaces the global operator new/delete of
// this test binary; it counts only while a test has switched it on, so
// GoogleTest's own allocations stay out of the numbers.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <thread>

#include "planning/planner.hpp"
#include "planning/smoothing.hpp"
#include "planning_fixtures.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

void* counted(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) {
  return counted(n);
}
void* operator new[](std::size_t n) {
  return counted(n);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

using namespace mecanum;
using namespace mecanum::testing;

namespace {

/// Allocations made by f().
template <class F>
long allocations_in(F&& f) {
  g_allocations = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_allocations.load();
}

Scene bench_scene(const char* name) {
  auto s = load_scene(std::string(MECANUM_SOURCE_DIR) + "/bench/scenes/" + name + ".yaml");
  EXPECT_TRUE(s) << s.error();
  return *s;
}

PlannerOptions options_for(const char* planner, std::uint64_t seed) {
  PlannerOptions o;
  o.planner = planner;
  o.seed = seed;
  o.max_time = 10.0;  // the iteration bound decides: repeatable
  if (std::string(planner) == "rrt-star") o.max_iterations = 4000;
  return o;
}

}  // namespace

TEST(PlannerAlloc, CounterSeesAllocations) {
  // The oracle itself: a vector that grows must be counted.
  EXPECT_GE(allocations_in([] { std::vector<int> v(100); }), 1);
}

TEST(PlannerAlloc, SecondAndLaterSolvesAllocateNothing) {
  // A margin that keeps its full value on these scenes (lab: the default
  // 60 mm; clutter has no path with 60 mm), so the usual path runs: search,
  // smoothing (roadmap, shortcuts, corner cutting), clearance annotation.
  for (const auto& [name, margin] :
       {std::pair{"ompl-lab", kDefaultSafetyMargin}, std::pair{"ompl-clutter", 10.0}}) {
    Scene s = bench_scene(name);
    s.safety_margin = margin;
    const ConfigurationSpace cs(s);
    for (const char* planner : {"rrt", "rrt-connect", "rrt-star", "visibility"}) {
      for (std::size_t attempts : {std::size_t{1}, std::size_t{3}}) {
        SCOPED_TRACE(std::string(name) + " " + planner + " attempts " + std::to_string(attempts));
        PlanContext ctx;
        PlanResult r;
        auto o = options_for(planner, 5);
        o.attempts = attempts;
        const PlanningProblem pb{&cs, s.start.position(), s.goal.position()};
        ctx.plan(pb, o, r);  // first solve: the buffers grow
        ASSERT_TRUE(r.ok()) << r.message;
        ASSERT_FALSE(r.margin_reduced);
        ASSERT_TRUE(r.warnings.empty());
        const std::vector<Vec2> first = r.path;
        for (int k = 0; k < 3; ++k) {
          EXPECT_EQ(allocations_in([&] { ctx.plan(pb, o, r); }), 0) << "solve " << k + 2;
          EXPECT_EQ(r.path, first) << "the reused buffers changed the answer";
        }
        // Other seeds: once the buffers have grown to the largest of them,
        // the same seeds again allocate nothing.
        for (std::uint64_t seed = 10; seed < 20; ++seed) {
          o.seed = seed;
          ctx.plan(pb, o, r);
        }
        for (std::uint64_t seed = 10; seed < 20; ++seed) {
          o.seed = seed;
          EXPECT_EQ(allocations_in([&] { ctx.plan(pb, o, r); }), 0) << "seed " << seed;
          ASSERT_TRUE(r.ok());
          ASSERT_FALSE(r.margin_reduced) << "seed " << seed;
          ASSERT_TRUE(r.warnings.empty()) << "seed " << seed << ": " << r.warnings.front();
        }
      }
    }
  }
}

TEST(PlannerAlloc, ContextGivesTheSameAnswerAsPlan) {
  // plan() is a fresh context per call: a reused context must not leak state
  // from one problem into the next.
  PlanContext ctx;
  PlanResult r;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Scene s = random_scene(seed, SceneKind::kOpen);
    if (!std::isfinite(s.start.x) || !std::isfinite(s.goal.x)) continue;
    const ConfigurationSpace cs(s);
    for (const char* planner : {"rrt", "rrt-connect", "visibility"}) {
      auto o = options_for(planner, seed);
      o.max_iterations = 20000;
      o.reduce_margin = false;
      const PlanningProblem pb{&cs, s.start.position(), s.goal.position()};
      const PlanResult fresh = plan(pb, o);
      ctx.plan(pb, o, r);
      EXPECT_EQ(r.status, fresh.status) << planner << " seed " << seed;
      EXPECT_EQ(r.path, fresh.path) << planner << " seed " << seed;
      EXPECT_EQ(r.warnings, fresh.warnings) << planner << " seed " << seed;
    }
  }
}

TEST(PlannerAlloc, SmootherReusesItsBuffers) {
  const Scene s = bench_scene("ompl-clutter");
  const ConfigurationSpace cs(s);
  auto o = options_for("rrt-connect", 3);
  o.smooth = false;
  const PlanResult raw = plan({&cs, s.start.position(), s.goal.position()}, o);
  ASSERT_TRUE(raw.ok());
  Smoother sm;
  std::vector<Vec2> path = raw.path;
  sm.shortcut(cs, path, {});
  sm.tighten(cs, path, {});
  const std::vector<Vec2> once = path;
  path.reserve(4 * raw.path.size());
  EXPECT_EQ(allocations_in([&] {
              path.assign(raw.path.begin(), raw.path.end());
              sm.shortcut(cs, path, {});
              sm.tighten(cs, path, {});
            }),
            0);
  EXPECT_EQ(path, once);
}

TEST(Termination, CallersConditionCancelsASearch) {
  // A blocked scene: without the condition only the 10 s budget would end it.
  const Scene s = random_scene(2001, SceneKind::kBlocked);
  const ConfigurationSpace cs(s);
  for (const char* planner : {"rrt", "rrt-connect", "rrt-star"}) {
    PlannerOptions o;
    o.planner = planner;
    o.max_iterations = 1u << 30;
    o.max_time = 10.0;
    int polls = 0;
    const auto t0 = std::chrono::steady_clock::now();
    const PlanResult r =
        plan({&cs, s.start.position(), s.goal.position()}, o, [&] { return ++polls >= 3; });
    const double s_taken =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.status, PlanStatus::kNoPath) << planner;
    EXPECT_NE(r.message.find("cancelled"), std::string::npos) << r.message;
    // Polled every 32 iterations: three polls are about 100 iterations.
    EXPECT_LE(r.iterations, 200u) << planner;
    EXPECT_LT(s_taken, 1.0) << planner;
  }
}

TEST(Termination, FlagFromAnotherThreadCancels) {
  const Scene s = random_scene(2003, SceneKind::kBlocked);
  const ConfigurationSpace cs(s);
  PlannerOptions o;
  o.max_iterations = 1u << 30;
  o.max_time = 20.0;
  std::atomic<bool> cancel{false};
  std::thread worker([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    cancel = true;
  });
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult r = plan({&cs, s.start.position(), s.goal.position()}, o,
                            TerminationCondition::from_flag(cancel));
  const double taken = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  worker.join();
  EXPECT_EQ(r.status, PlanStatus::kNoPath);
  EXPECT_GE(taken, 0.025);
  EXPECT_LT(taken, 2.0);  // not the 20 s budget
}

TEST(Termination, EmptyConditionNeverFires) {
  const TerminationCondition never;
  EXPECT_FALSE(never());
  const Scene s = bench_scene("ompl-lab");
  const ConfigurationSpace cs(s);
  EXPECT_TRUE(plan({&cs, s.start.position(), s.goal.position()}, {}, never).ok());
}

TEST(DefaultStep, FromObstacleSpacingAndExtent) {
  // sqrt(area / (obstacles + 1)), at most 0.4 x the diagonal.
  const std::pair<const char*, double> cases[] = {{"ompl-lab", std::sqrt(3000.0 * 2000 / 4)},
                                                  {"ompl-clutter", std::sqrt(4000.0 * 3000 / 31)},
                                                  {"ompl-narrow", std::sqrt(3000.0 * 2000 / 5)}};
  for (const auto& [name, expected] : cases) {
    const ConfigurationSpace cs(bench_scene(name));
    EXPECT_NEAR(default_step(cs), expected, 1e-9) << name;
  }
  Scene empty;
  empty.workspace = {0, 1000, 0, 500};
  EXPECT_NEAR(default_step(ConfigurationSpace(empty)), 0.4 * std::hypot(1000.0, 500.0), 1e-9);
  // Step 0 means the default; an explicit step is used as given.
  const Scene s = random_scene(1005, SceneKind::kNarrow);
  const ConfigurationSpace cs(s);
  PlannerOptions o;
  o.allowance = 0;
  o.reduce_margin = false;
  o.step = 0;
  EXPECT_TRUE(plan({&cs, s.start.position(), s.goal.position()}, o).ok());
  o.step = -1;
  EXPECT_EQ(plan({&cs, s.start.position(), s.goal.position()}, o).status,
            PlanStatus::kInvalidInput);
}
