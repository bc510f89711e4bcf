// Tracking on short moves with large turns (issue 16): the true vehicle's
// position error against its reference while it moves, through the mission
// engine in lockstep with the simulated lab (default noise, the kit's sonars,
// so the heading swings across their blind sectors on top of the planned turn).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <fmt/format.h>

#include "lockstep.hpp"
#include "planning/scene.hpp"
#include "service_rig.hpp"
#include "sweep.hpp"

using namespace mecanum;
using namespace mecanum::testing;
using service::Mode;

namespace {

Scene turn_and_translate() {
  return load_source_scene("tests/scenes/turn-and-translate.yaml");
}

}  // namespace

// 0.88 m while turning 3.06 rad, there and back (both turn directions): the wheels
// cannot give the planned turn, the swing and the translation at once. The judged
// bound is RMS <= 3 mm at 200 mm/s; a uniform cut of the command measured 5-8 mm.
TEST(Tracking, ShortMoveWithALargeTurnStaysOnItsReference) {
  const Scene scene = turn_and_translate();
  const int seeds = kSanitized ? 1 : 3;  // under the sanitizers one seed: the code paths
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(seeds); ++seed) {
    Lockstep l(scene, seed);
    l.start();
    for (const Pose2& goal : {scene.goal, scene.start}) {
      const std::size_t from = l.log.size();
      const auto submitted = l.engine.submit({goal, {}}, l.sim.now());
      ASSERT_TRUE(submitted.ok()) << submitted.message;
      const std::uint64_t id = submitted.mission_id;
      const auto ended = [&] {
        const auto& m = l.engine.state().mission;
        return m && m->id == id && m->ended();
      };
      // Bounded: the move is planned in ~6 s; docking ends within 3 s of it.
      for (int k = 0; k < 150 && !ended(); ++k) l.run(0.1);
      ASSERT_TRUE(ended()) << "mission " << id << " still running after 15 s";
      const std::string what =
          fmt::format("seed {} to ({:.0f}, {:.0f}, {:.2f})", seed, goal.x, goal.y, goal.phi);
      ASSERT_EQ(l.engine.state().mission->status, service::MissionStatus::kReached) << what;
      double sq = 0;
      long n = 0;
      for (std::size_t i = from; i < l.log.size(); ++i) {
        if (l.log[i].mission != id || l.log[i].mode != Mode::kMoving) continue;
        const Vec2 e = l.truth[i].position() - l.log[i].reference.position();
        sq += e.dot(e);
        ++n;
      }
      ASSERT_GT(n, 300) << what;  // it moved (3 s and more)
      const double rms = std::sqrt(sq / static_cast<double>(n));
      EXPECT_LE(rms, 3.0) << what;
      EXPECT_FALSE(l.sim.world().vehicle().collided()) << what;
      std::printf("  %s: true RMS tracking %.2f mm over %ld ticks\n", what.c_str(), rms, n);
    }
  }
}
