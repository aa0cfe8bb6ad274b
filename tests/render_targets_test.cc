// The shipped target files of the render scenarios (datasets/targets/render_*.json): each reads
// (ReadTargetFile) and says what its scenario draws — the same line sets (names, directions,
// offsets), each line's painted width, paint and dashes as the scenario's `appearance`, or the
// scenario's chessboard — with the camera's X of the scenario's mount and a mount guess near the
// mount, so that a scenario and its target cannot drift apart.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "groundcal/simulator.h"
#include "groundcal/target.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::SourcePath;

// The scenario's look of line `j` of set `name` (the defaults for a set it does not list).
MarkingLook LookOf(const Appearance& a, const std::string& name, std::size_t j) {
  const auto found = a.markings.find(name);
  if (found == a.markings.end()) return MarkingLook{};
  return found->second.lines.empty() ? found->second.look : found->second.lines.at(j);
}

Marking TargetMarking(MarkingPaint paint) {
  switch (paint) {
    case MarkingPaint::kBright:
      return Marking::kBright;
    case MarkingPaint::kDark:
      return Marking::kDark;
    case MarkingPaint::kEdge:
      return Marking::kEdge;
  }
  return Marking::kBright;
}

void ExpectTargetOfScenario(const std::string& name) {
  SCOPED_TRACE(name);
  const Scenario scenario = ReadScenarioFile(SourcePath("datasets/scenarios/" + name + ".json"));
  const Target target = ReadTargetFile(SourcePath("datasets/targets/" + name + ".json"));
  ASSERT_TRUE(scenario.appearance.has_value());
  const Appearance& a = *scenario.appearance;

  if (a.chessboard) {
    // The board's target: its pattern and squares; G is the board's, so the camera's X there
    // is the mount's less the first inner corner's X.
    ASSERT_TRUE(target.chessboard.has_value());
    EXPECT_EQ(target.chessboard->columns, a.chessboard->columns);
    EXPECT_EQ(target.chessboard->rows, a.chessboard->rows);
    EXPECT_EQ(target.chessboard->square, a.chessboard->square);
    EXPECT_NEAR(target.camera_x, scenario.mount.x - a.chessboard->origin.x(), 1e-12);
  } else {
    const std::vector<LineSet> sets = target.DatasetLineSets();
    ASSERT_EQ(sets.size(), scenario.line_sets.size());
    for (std::size_t k = 0; k < sets.size(); ++k) {
      const LineSet& want = scenario.line_sets[k];
      EXPECT_EQ(sets[k].name, want.name);
      EXPECT_EQ(sets[k].direction_deg, want.direction_deg) << want.name;
      EXPECT_EQ(sets[k].offsets, want.offsets) << want.name;
      for (std::size_t j = 0; j < want.offsets.size(); ++j) {
        const ResolvedLine line = target.line_sets[k].Line(j);
        const MarkingLook look = LookOf(a, want.name, j);
        EXPECT_EQ(line.marking, TargetMarking(look.paint)) << want.name << "[" << j << "]";
        // An edge has no width (the target's is 0; the appearance's is not used).
        if (look.paint != MarkingPaint::kEdge) {
          EXPECT_EQ(line.marking_width, look.width) << want.name << "[" << j << "]";
        }
        EXPECT_EQ(line.dashed, look.dashed) << want.name << "[" << j << "]";
      }
    }
    EXPECT_EQ(target.camera_x, scenario.mount.x);
  }

  // A person's guess: a few degrees and some ten percent off the mount, not the mount itself.
  ASSERT_TRUE(target.mount_guess.has_value());
  const GroundPose& guess = *target.mount_guess;
  const MountOptions& mount = scenario.mount;
  EXPECT_LE(std::abs(guess.yaw - mount.yaw), 5.0);
  EXPECT_LE(std::abs(guess.pitch - mount.pitch), 5.0);
  EXPECT_LE(std::abs(guess.roll - mount.roll), 5.0);
  EXPECT_LE(std::abs(guess.height / mount.height - 1.0), 0.2);
  EXPECT_NE(guess.height, mount.height) << "a guess, not the truth";
  ASSERT_TRUE(target.roi.has_value());
  EXPECT_LT(target.roi->far, 200.0);
}

TEST(RenderTargetsTest, EachTargetSaysWhatItsScenarioDraws) {
  for (const char* name :
       {"render_road", "render_floor_grid", "render_track", "render_board", "render_road_obstacle",
        "render_road_edge", "render_road_curve", "render_undulating_road"}) {
    ExpectTargetOfScenario(name);
  }
}

}  // namespace
}  // namespace groundcal
