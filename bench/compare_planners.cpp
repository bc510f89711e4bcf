// rrt-connect against OMPL's RRTConnect on the shared benchmark scenes
// (bench/scenes/, copies of the project lead's bench-scenes/), measured the way
// an application sees it (docs/benchmarks.md, "Planning against OMPL"):
//
//   build/bin/mecanum-compare-planners [--runs N] [--repeats R]
//       [--heap default|fragmented|both] [--json FILE]
//
// - Interleaved: in every run both sides solve the same scene, in alternating
//   order (ours first on even runs, OMPL first on odd ones), so that neither
//   side gets a warmer cache, a quieter machine or a heap the other one left.
// - Each side keeps its planner object between runs, as an application would
//   (ours: one PlanContext; OMPL: one SimpleSetup, clear() before each solve).
// - --heap fragmented: between runs, allocations of mixed sizes (16 B to
//   1 MiB) are made and about half of them freed, the rest kept alive, so
//   that solves run in a fragmented heap like a busy process's.
// - Repeats: the medians of each repeat give the spread; the table shows the
//   median over all runs, its quartiles, and the min-max of repeat medians.
// - --json: one record per run and side (OMPL Benchmark style: the
//   experiment, planner, run and its measured properties).
//
// Same collision semantics on both sides: OMPL's state validity checker and
// motion validator call our exact ConfigurationSpace (point and whole-segment
// tests), so only the algorithms differ. The scenes are planned with
// safety_margin 0 (the OMPL anchor was measured without a margin) and
// allowance 0 (the margin-0 paths graze obstacles by 0.001 mm by design).
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "planning/planner.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;
using namespace mecanum;

namespace {

using Clock = std::chrono::steady_clock;
double us_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double x = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(x);
  const double f = x - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

bool valid(const ConfigurationSpace& cs, const std::vector<Vec2>& p) {
  for (std::size_t i = 1; i < p.size(); ++i)
    if (!cs.segment_free(p[i - 1], p[i])) return false;
  return p.size() >= 2;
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

/// One run of one side.
struct Record {
  std::string scene, experiment, planner, heap;
  int repeat = 0, run = 0;
  bool first = false;  ///< ran before the other side in this run
  double range = 0;
  bool solved = false, valid = false;
  double time_us = 0, length = 0;  ///< first solution, or the smoothed path
  double simplify_us = 0;          ///< OMPL: simplifyMax alone; ours: smoothing alone
};

/// OMPL RRTConnect, one SimpleSetup kept across runs (range < 0: OMPL's default).
class OmplSide {
 public:
  OmplSide(const Scene& scene, const ConfigurationSpace& cs, double range) : cs_(cs) {
    auto space = std::make_shared<ob::RealVectorStateSpace>(2);
    ob::RealVectorBounds bounds(2);
    bounds.setLow(0, scene.workspace.xmin), bounds.setHigh(0, scene.workspace.xmax);
    bounds.setLow(1, scene.workspace.ymin), bounds.setHigh(1, scene.workspace.ymax);
    space->setBounds(bounds);
    ss_ = std::make_unique<og::SimpleSetup>(space);
    ss_->setStateValidityChecker([&cs](const ob::State* s) {
      const auto* r = s->as<ob::RealVectorStateSpace::StateType>();
      return cs.point_free({r->values[0], r->values[1]});
    });
    ss_->getSpaceInformation()->setMotionValidator(
        std::make_shared<ExactMotionValidator>(ss_->getSpaceInformation(), cs));
    ob::ScopedState<> start(space), goal(space);
    start[0] = scene.start.x, start[1] = scene.start.y;
    goal[0] = scene.goal.x, goal[1] = scene.goal.y;
    ss_->setStartAndGoalStates(start, goal);
    planner_ = std::make_shared<og::RRTConnect>(ss_->getSpaceInformation());
    if (range > 0) planner_->setRange(range);
    ss_->setPlanner(planner_);
    ss_->setup();  // the default range (0.2 x the space's extent) is set here
    range_ = planner_->getRange();
  }
  [[nodiscard]] double range() const { return range_; }
  void run(bool simplify, Record& rec) {
    ss_->clear();
    const auto t0 = Clock::now();
    // A plain function condition: solve(double) would start a timer thread
    // per call, whose start-up cost would dominate these sub-millisecond runs.
    const auto deadline = t0 + std::chrono::seconds(1);
    const ob::PlannerStatus solved =
        ss_->solve(ob::PlannerTerminationCondition([&] { return Clock::now() > deadline; }));
    rec.solved = solved == ob::PlannerStatus::EXACT_SOLUTION;
    if (!rec.solved) {
      rec.time_us = us_since(t0);
      return;
    }
    og::PathGeometric& path = ss_->getSolutionPath();
    if (simplify) {
      const auto s0 = Clock::now();
      og::PathSimplifier simp(ss_->getSpaceInformation());
      simp.simplifyMax(path);
      rec.simplify_us = us_since(s0);
    }
    rec.time_us = us_since(t0);
    rec.length = path.length();
    rec.valid = valid(cs_, to_path(path));
  }

 private:
  const ConfigurationSpace& cs_;
  std::unique_ptr<og::SimpleSetup> ss_;
  std::shared_ptr<og::RRTConnect> planner_;
  double range_ = 0;
};

/// Ours: one PlanContext kept across runs (step 0: the scene's default).
class OurSide {
 public:
  OurSide(const Scene& scene, const ConfigurationSpace& cs, double step) : scene_(scene), cs_(cs) {
    o_.planner = "rrt-connect";
    o_.step = step;
    o_.attempts = 1;  // one search: what is compared is one search and its smoothing
    o_.allowance = 0;
    o_.reduce_margin = false;
  }
  [[nodiscard]] double range() const { return o_.step > 0 ? o_.step : cs_.default_step(); }
  void run(bool smooth, std::uint64_t seed, Record& rec) {
    o_.smooth = smooth;
    o_.seed = seed;
    const auto t0 = Clock::now();
    ctx_.plan({&cs_, scene_.start.position(), scene_.goal.position()}, o_, result_);
    rec.time_us = us_since(t0);
    rec.solved = result_.ok();
    rec.length = result_.length;
    rec.simplify_us = result_.smoothing_us;
    rec.valid = rec.solved && valid(cs_, result_.path);
  }

 private:
  const Scene& scene_;
  const ConfigurationSpace& cs_;
  PlannerOptions o_;
  PlanContext ctx_;
  PlanResult result_;
};

/// Keeps a changing population of blocks of mixed sizes alive between runs.
class HeapChurn {
 public:
  void churn(std::mt19937_64& rng) {
    std::uniform_int_distribution<int> log_size(4, 19);  // 16 B ... 512 KiB, + up to as much
    for (int k = 0; k < 64; ++k) {
      const std::size_t n = std::size_t{1} << log_size(rng);
      auto p = std::make_unique<char[]>(n + rng() % n);
      p[0] = 1;  // touch it
      live_.push_back(std::move(p));
    }
    // Free about half, at random positions: holes of every size between live blocks.
    for (std::size_t i = 0; i < live_.size();)
      if (rng() % 2) {
        live_[i] = std::move(live_.back());
        live_.pop_back();
      } else {
        ++i;
      }
    while (live_.size() > 2000) live_.erase(live_.begin());
  }

 private:
  std::vector<std::unique_ptr<char[]>> live_;
};

struct Experiment {
  const char* name;
  double ours_step;   ///< 0: our default
  double ompl_range;  ///< < 0: OMPL's default
  bool smooth;
};

/// One run as a row of the JSON's "runs" table (columns in kRunColumns).
void print_json_run(std::FILE* f, const Record& r, bool& first_row) {
  std::fprintf(f, "%s\n      [%d, %d, %d, %d, %d, %.2f, %.2f, %.2f]", first_row ? "" : ",",
               r.repeat, r.run, r.first ? 1 : 0, r.solved ? 1 : 0, r.valid ? 1 : 0, r.time_us,
               r.length, r.simplify_us);
  first_row = false;
}
constexpr const char* kRunColumns =
    "[\"repeat\", \"run\", \"ran first\", \"solved\", \"valid\", \"time us\", "
    "\"length mm\", \"simplify us\"]";

}  // namespace

int main(int argc, char** argv) {
  int runs = 200, repeats = 5;
  std::string heap = "default", json;
  for (int i = 1; i < argc; ++i) {
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", argv[i]);
        std::exit(2);
      }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--runs"))
      runs = std::max(1, std::atoi(next()));
    else if (!std::strcmp(argv[i], "--repeats"))
      repeats = std::max(1, std::atoi(next()));
    else if (!std::strcmp(argv[i], "--heap"))
      heap = next();
    else if (!std::strcmp(argv[i], "--json"))
      json = next();
    else {
      std::fprintf(stderr,
                   "usage: %s [--runs N] [--repeats R] [--heap default|fragmented|both] "
                   "[--json FILE]\n",
                   argv[0]);
      return 2;
    }
  }
  if (heap != "default" && heap != "fragmented" && heap != "both") {
    std::fprintf(stderr, "--heap: default, fragmented or both\n");
    return 2;
  }
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(1);
  std::FILE* jf = json.empty() ? nullptr : std::fopen(json.c_str(), "w");
  if (!json.empty() && !jf) {
    std::fprintf(stderr, "cannot write %s\n", json.c_str());
    return 1;
  }
  // OMPL Benchmark style: the run properties are declared once, each run is
  // one row; one entry per (heap, scene, experiment, planner).
  bool first_entry = true;
  if (jf)
    std::fprintf(
        jf,
        "{\"ompl_version\": \"%d.%d.%d\", \"runs\": %d, \"repeats\": %d,\n \"run_properties\": "
        "%s,\n \"experiments\": [",
        OMPL_MAJOR_VERSION, OMPL_MINOR_VERSION, OMPL_PATCH_VERSION, runs, repeats, kRunColumns);

  const Experiment experiments[] = {
      {"first solution, 150 mm", 150.0, 150.0, false},
      {"first solution, defaults", 0.0, -1.0, false},
      {"smoothed, defaults", 0.0, -1.0, true},
      {"smoothed, OMPL at 150 mm", 0.0, 150.0, true},
      {"smoothed, 150 mm", 150.0, 150.0, true},
  };
  std::printf(
      "%d interleaved runs x %d repeats per row; wall time; ours: one search (attempts = 1).\n\n",
      runs, repeats);
  std::printf(
      "| heap | scene | experiment | step ours / OMPL mm | ours median µs [p25-p75] (repeat "
      "medians) | OMPL median µs [p25-p75] (repeat medians) | ratio | ours len /opt | OMPL len "
      "/opt | smoothing µs ours / simplifyMax | solved ours / OMPL | invalid |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::string> heaps;
  if (heap != "fragmented") heaps.push_back("default");
  if (heap != "default") heaps.push_back("fragmented");
  for (const std::string& hp : heaps) {
    HeapChurn churn;
    std::mt19937_64 churn_rng(99);
    for (const char* name : {"ompl-lab", "ompl-clutter", "ompl-narrow"}) {
      auto loaded = load_scene(std::string(MECANUM_SOURCE_DIR) + "/bench/scenes/" + name + ".yaml");
      if (!loaded) {
        std::fprintf(stderr, "%s\n", loaded.error().c_str());
        return 1;
      }
      Scene scene = *loaded;
      scene.safety_margin = 0;  // as the OMPL anchor was measured (bench-scenes/README.md)
      const ConfigurationSpace cs(scene);
      PlannerOptions vo;
      vo.planner = "visibility";
      vo.allowance = 0;
      const double opt =
          plan({&cs, scene.start.position(), scene.goal.position()}, vo).optimal_length;
      const std::string short_name = std::string(name).substr(5);
      for (const Experiment& ex : experiments) {
        OurSide ours(scene, cs, ex.ours_step);
        OmplSide ompl(scene, cs, ex.ompl_range);
        std::vector<double> t[2], len[2], sm[2], med[2];
        std::vector<Record> rows[2];
        int solved[2] = {0, 0}, invalid = 0;
        for (int rep = 0; rep < repeats; ++rep) {
          std::vector<double> rt[2];
          for (int run = 0; run < runs; ++run) {
            if (hp == "fragmented") churn.churn(churn_rng);
            const bool ours_first = run % 2 == 0;
            for (int side_k = 0; side_k < 2; ++side_k) {
              const int side = ours_first ? side_k : 1 - side_k;  // 0 ours, 1 OMPL
              Record rec;
              rec.scene = short_name, rec.experiment = ex.name, rec.heap = hp;
              rec.repeat = rep, rec.run = run, rec.first = side_k == 0;
              if (side == 0) {
                rec.planner = "rrt-connect", rec.range = ours.range();
                ours.run(ex.smooth, static_cast<std::uint64_t>(rep * runs + run) + 1, rec);
              } else {
                rec.planner = "OMPL RRTConnect", rec.range = ompl.range();
                ompl.run(ex.smooth, rec);
              }
              if (rec.solved) {
                ++solved[side];
                rt[side].push_back(rec.time_us);
                t[side].push_back(rec.time_us);
                len[side].push_back(rec.length / opt);
                sm[side].push_back(rec.simplify_us);
                if (!rec.valid) ++invalid;
              }
              if (jf) rows[side].push_back(rec);
            }
          }
          for (int s = 0; s < 2; ++s) med[s].push_back(quantile(rt[s], 0.5));
        }
        for (int side = 0; side < 2 && jf; ++side) {
          std::fprintf(jf,
                       "%s\n  {\"heap\": \"%s\", \"scene\": \"%s\", \"experiment\": \"%s\", "
                       "\"planner\": \"%s\", \"range\": %.3f, \"optimal_length\": %.3f, "
                       "\"runs\": [",
                       first_entry ? "" : ",", hp.c_str(), short_name.c_str(), ex.name,
                       side == 0 ? "rrt-connect" : "OMPL RRTConnect",
                       side == 0 ? ours.range() : ompl.range(), opt);
          first_entry = false;
          bool first_row = true;
          for (const Record& rec : rows[side]) print_json_run(jf, rec, first_row);
          std::fprintf(jf, "]}");
        }
        auto cell = [&](int s) {
          char b[160];
          std::snprintf(b, sizeof b, "%.1f [%.1f-%.1f] (%.1f-%.1f)", quantile(t[s], 0.5),
                        quantile(t[s], 0.25), quantile(t[s], 0.75),
                        *std::min_element(med[s].begin(), med[s].end()),
                        *std::max_element(med[s].begin(), med[s].end()));
          return std::string(b);
        };
        std::printf(
            "| %s | %s | %s | %.0f / %.0f | %s | %s | %.2f | %.3f | %.3f | %.1f / %.1f | %d / %d | "
            "%d |\n",
            hp.c_str(), short_name.c_str(), ex.name, ours.range(), ompl.range(), cell(0).c_str(),
            cell(1).c_str(), quantile(t[0], 0.5) / quantile(t[1], 0.5), quantile(len[0], 0.5),
            quantile(len[1], 0.5), quantile(sm[0], 0.5), quantile(sm[1], 0.5), solved[0], solved[1],
            invalid);
        std::fflush(stdout);
      }
    }
  }
  if (jf) {
    std::fprintf(jf, "\n]}\n");  // experiments, document
    std::fclose(jf);
  }
  return 0;
}
