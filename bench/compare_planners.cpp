// Planner comparison against OMPL on the shared benchmark scenes
// (bench/scenes/, copied from the project lead's bench-scenes/). Prints a
// markdown table; docs/benchmarks.md records it with this command:
//   build/bin/mecanum-compare-planners [runs]
//
// Same collision semantics on both sides: OMPL's state validity checker and
// motion validator call our exact ConfigurationSpace (point and whole-segment
// tests), so only the algorithms differ. OMPL: RealVectorStateSpace(2), range
// 150 mm, default goal bias, solve() wall time; simplifyMax for smoothing.
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "planning/planner.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;
using namespace mecanum;

namespace {

struct Stats {
  std::string planner;
  int runs = 0, ok = 0, invalid = 0;
  std::vector<double> time_us, raw, smooth, smooth_us;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, q * (v.size() - 1) + 0.5))];
}

bool valid(const ConfigurationSpace& cs, const std::vector<Vec2>& p) {
  for (std::size_t i = 1; i < p.size(); ++i)
    if (!cs.segment_free(p[i - 1], p[i])) return false;
  return !p.empty();
}

class ExactMotionValidator : public ob::MotionValidator {
 public:
  ExactMotionValidator(const ob::SpaceInformationPtr& si, const ConfigurationSpace& cs)
      : ob::MotionValidator(si), cs_(cs) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    const auto* ra = a->as<ob::RealVectorStateSpace::StateType>();
    const auto* rb = b->as<ob::RealVectorStateSpace::StateType>();
    return cs_.segment_free({ra->values[0], ra->values[1]}, {rb->values[0], rb->values[1]});
  }
  bool checkMotion(const ob::State* a, const ob::State* b,
                   std::pair<ob::State*, double>& last) const override {
    if (checkMotion(a, b)) return true;
    si_->copyState(last.first, a);  // conservative: no partial progress reported
    last.second = 0.0;
    return false;
  }

 private:
  const ConfigurationSpace& cs_;
};

std::vector<Vec2> to_path(const og::PathGeometric& p) {
  std::vector<Vec2> out;
  for (std::size_t i = 0; i < p.getStateCount(); ++i) {
    const auto* s = p.getState(i)->as<ob::RealVectorStateSpace::StateType>();
    out.push_back({s->values[0], s->values[1]});
  }
  return out;
}

Stats run_ompl(const std::string& name, const Scene& scene, const ConfigurationSpace& cs,
               int runs) {
  Stats st;
  st.planner = "OMPL " + name;
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, scene.workspace.xmin), bounds.setHigh(0, scene.workspace.xmax);
  bounds.setLow(1, scene.workspace.ymin), bounds.setHigh(1, scene.workspace.ymax);
  space->setBounds(bounds);
  for (int run = 0; run < runs; ++run) {
    og::SimpleSetup ss(space);
    ss.setStateValidityChecker([&](const ob::State* s) {
      const auto* r = s->as<ob::RealVectorStateSpace::StateType>();
      return cs.point_free({r->values[0], r->values[1]});
    });
    ss.getSpaceInformation()->setMotionValidator(
        std::make_shared<ExactMotionValidator>(ss.getSpaceInformation(), cs));
    ob::ScopedState<> start(space), goal(space);
    start[0] = scene.start.x, start[1] = scene.start.y, goal[0] = scene.goal.x,
    goal[1] = scene.goal.y;
    ss.setStartAndGoalStates(start, goal);
    if (name == "RRT") {
      auto p = std::make_shared<og::RRT>(ss.getSpaceInformation());
      p->setRange(150);
      ss.setPlanner(p);
    } else if (name == "RRTConnect") {
      auto p = std::make_shared<og::RRTConnect>(ss.getSpaceInformation());
      p->setRange(150);
      ss.setPlanner(p);
    } else {
      auto p = std::make_shared<og::RRTstar>(ss.getSpaceInformation());
      p->setRange(150);
      ss.setPlanner(p);
      auto obj = std::make_shared<ob::PathLengthOptimizationObjective>(ss.getSpaceInformation());
      obj->setCostThreshold(
          ob::Cost(std::numeric_limits<double>::infinity()));  // stop at the first
      ss.setOptimizationObjective(obj);
    }
    ss.setup();
    // A plain function condition: solve(double) would start a timer thread
    // per call, whose start-up cost would dominate these sub-millisecond runs.
    const auto t0 = std::chrono::steady_clock::now();
    const auto deadline = t0 + std::chrono::seconds(1);
    const ob::PlannerStatus solved = ss.solve(ob::PlannerTerminationCondition(
        [&] { return std::chrono::steady_clock::now() > deadline; }));
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    ++st.runs;
    if (solved != ob::PlannerStatus::EXACT_SOLUTION) continue;
    ++st.ok;
    og::PathGeometric path = ss.getSolutionPath();
    st.time_us.push_back(us);
    st.raw.push_back(path.length());
    og::PathSimplifier simp(ss.getSpaceInformation());
    const auto s0 = std::chrono::steady_clock::now();
    simp.simplifyMax(path);
    st.smooth_us.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - s0).count());
    st.smooth.push_back(path.length());
    if (!valid(cs, to_path(path))) ++st.invalid;
  }
  return st;
}

Stats run_ours(const std::string& name, const ConfigurationSpace& cs, const Scene& scene, int runs,
               double budget, std::size_t attempts = PlannerOptions{}.attempts) {
  Stats st;
  st.planner = name;
  if (attempts != PlannerOptions{}.attempts)
    st.planner += " (" + std::to_string(attempts) + " attempt)";
  for (int run = 0; run < runs; ++run) {
    PlannerOptions o;
    o.planner = name;
    o.seed = static_cast<std::uint64_t>(run) + 1;
    o.max_time = budget;
    o.attempts = attempts;
    const PlanResult r = plan({&cs, scene.start.position(), scene.goal.position()}, o);
    ++st.runs;
    if (!r.ok()) continue;
    ++st.ok;
    st.time_us.push_back(r.time_us);
    st.raw.push_back(r.raw_length);
    st.smooth.push_back(r.length);
    st.smooth_us.push_back(r.smoothing_us);
    if (!valid(cs, r.path)) ++st.invalid;
  }
  return st;
}

void print_row(const std::string& scene, const Stats& s, double opt) {
  const double raw = percentile(s.raw, 0.5), sm = percentile(s.smooth, 0.5);
  const auto within =
      std::count_if(s.smooth.begin(), s.smooth.end(), [&](double l) { return l <= 1.03 * opt; });
  std::printf("| %s | %s | %.1f | %.0f | %.0f | %.0f (%.3f) | %.0f (%.3f) | %.0f | %.0f | %d |\n",
              scene.c_str(), s.planner.c_str(), 100.0 * s.ok / std::max(1, s.runs),
              percentile(s.time_us, 0.5), percentile(s.time_us, 0.95), raw, raw / opt, sm, sm / opt,
              s.smooth.empty() ? 0.0 : 100.0 * within / s.smooth.size(),
              percentile(s.smooth_us, 0.5), s.invalid);
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 200;
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(1);
  std::printf("%d seeded runs per planner and scene; times are wall time on this machine.\n\n",
              runs);
  std::printf(
      "| scene | planner | success %% | first sol. median µs | p95 µs | raw len median mm (/opt) | "
      "smoothed len median mm (/opt) | %% smoothed ≤1.03·opt | smoothing median µs | invalid paths "
      "|\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::string> ratios;
  for (const char* name : {"ompl-lab", "ompl-clutter", "ompl-narrow"}) {
    const auto scene =
        load_scene(std::string(MECANUM_SOURCE_DIR) + "/bench/scenes/" + name + ".yaml");
    if (!scene) {
      std::fprintf(stderr, "%s\n", scene.error().c_str());
      return 1;
    }
    const ConfigurationSpace cs(*scene);
    const std::string short_name = std::string(name).substr(5);
    Stats vis = run_ours("visibility", cs, *scene, runs, 1.0);
    PlannerOptions vo;
    vo.planner = "visibility";
    const double opt =
        plan({&cs, scene->start.position(), scene->goal.position()}, vo).optimal_length;
    print_row(short_name, vis, opt);
    const Stats ours[] = {run_ours("rrt", cs, *scene, runs, 1.0),
                          run_ours("rrt-connect", cs, *scene, runs, 1.0),
                          run_ours("rrt-connect", cs, *scene, runs, 1.0, 1),
                          run_ours("rrt-star", cs, *scene, std::max(1, runs / 4), 0.1)};
    // rrt-star is anytime: its lengths are after its 0.1 s budget, its time is to the first
    // solution.
    for (const auto& s : ours) print_row(short_name, s, opt);
    const Stats peers[] = {run_ompl("RRT", *scene, cs, runs),
                           run_ompl("RRTConnect", *scene, cs, runs),
                           run_ompl("RRTstar", *scene, cs, runs)};
    for (const auto& s : peers) print_row(short_name, s, opt);
    ratios.push_back(
        std::string(short_name) + ": rrt-connect / OMPL RRTConnect median first-solution time = " +
        std::to_string(percentile(ours[1].time_us, 0.5) / percentile(peers[1].time_us, 0.5)));
  }
  std::printf("\n");
  for (const auto& r : ratios) std::printf("- %s\n", r.c_str());
  return 0;
}
