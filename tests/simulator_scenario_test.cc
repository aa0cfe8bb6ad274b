// Tests of the scenario reader (ReadScenario) and of Scenario::Check: the defaults of a minimal
// scenario, the example scenarios, and the message of every kind of bad scenario, which names
// the source and the key.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/closed_form.h"
#include "groundcal/error.h"
#include "groundcal/road.h"
#include "groundcal/simulator.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::SourcePath;

Scenario LoadScenario(const std::string& name) {
  return ReadScenarioFile(SourcePath("datasets/scenarios/" + name + ".json"));
}

const char kMinimalScenario[] = R"({
  "format": "groundcal-scenario",
  "version": 1,
  "camera": {"width": 640, "height": 480, "fx": 480, "fy": 480, "cx": 320, "cy": 240},
  "mount": {"pitch": -10, "height": 0.6},
  "line_sets": [{"name": "track", "offsets": [-1.22, 0, 1.22]}],
  "x-note": "keys that start with x- are allowed anywhere"
})";

Scenario ReadText(const std::string& text) {
  std::istringstream in(text);
  return ReadScenario(in, "test.json");
}

// The minimal scenario with `before` replaced by `after`.
std::string Edit(const std::string& before, const std::string& after) {
  std::string text = kMinimalScenario;
  const size_t at = text.find(before);
  EXPECT_NE(at, std::string::npos) << before;
  return text.replace(at, before.size(), after);
}

TEST(ScenarioReaderTest, ReadsTheMinimalScenarioWithDefaults) {
  const Scenario s = ReadText(kMinimalScenario);
  EXPECT_EQ(s.mount.pitch, -10.0);
  EXPECT_EQ(s.mount.height, 0.6);
  EXPECT_EQ(s.road.type, RoadType::kFlat);
  EXPECT_EQ(s.observation.situation, Situation::kB);
  EXPECT_EQ(s.drive.frames, 100);
  EXPECT_EQ(s.seed, 1u);
  EXPECT_FALSE(s.checkerboard.has_value());
  EXPECT_EQ(Simulate(s).frames.size(), 100u);
}

TEST(ScenarioReaderTest, ReadsTheExampleScenarios) {
  for (const std::string name : {"paper_track", "undulating_road", "floor_grid"}) {
    EXPECT_NO_THROW(LoadScenario(name)) << name;
  }
  const Scenario s = LoadScenario("undulating_road");
  EXPECT_EQ(s.road.iso_class, 'C');
  EXPECT_EQ(s.drive.frames, 300);
  EXPECT_EQ(s.camera.distortion.size(), 5u);
  EXPECT_TRUE(s.checkerboard.has_value());
  EXPECT_EQ(LoadScenario("floor_grid").line_sets[1].direction_deg, 90.0);
}

TEST(ScenarioReaderTest, RefusesBadScenariosNamingThePath) {
  struct Case {
    std::string text;
    std::string expected;  // must appear in the message
  };
  const std::vector<Case> cases = {
      {Edit("\"x-note\"", "\"note\""), "test.json: note: unknown key"},
      {Edit("\"fx\": 480,", "\"fx\": 480, \"fz\": 1,"), "camera.fz: unknown key"},
      {Edit("\"width\": 640", "\"width\": 640.5"), "camera.width: expected an integer"},
      {Edit("\"fx\": 480,", "\"fx\": -480,"), "test.json: camera.fx: must be a finite number > 0"},
      {Edit("\"height\": 0.6", "\"height\": 0"), "mount.height: must be a finite number > 0"},
      {Edit("\"mount\": {\"pitch\": -10, \"height\": 0.6}", "\"mount\": {\"pitch\": -10}"),
       "mount.height: missing required key"},
      {Edit("\"groundcal-scenario\"", "\"groundcal-dataset\""), "format: expected"},
      {Edit("[-1.22, 0, 1.22]", "[-1.22, 0, 0]"), "line_sets[0].offsets[2]: equals offsets[1]"},
      {Edit("[-1.22, 0, 1.22]", "[-1.22, \"0\", 1.22]"),
       "line_sets[0].offsets[1]: expected a number"},
      {Edit("\"x-note\"", "\"mount_change\": {\"pitch\": 1}, \"x-n\""),
       "mount_change.time: missing required key"},
      {Edit("\"x-note\"", "\"mount_change\": {\"time\": -1}, \"x-n\""),
       "mount_change.time: must be a finite number >= 0"},
      {Edit("\"x-note\"", "\"mount_change\": {\"time\": 1, \"height\": -0.6}, \"x-n\""),
       "mount_change.height: moves the mount's height to 0.0 m, not > 0"},
      {Edit("\"x-note\"", "\"mount_change\": {\"time\": 1, \"pitch\": -80}, \"x-n\""),
       "mount_change.pitch: moves the mount's pitch to -90.0 deg"},
      {Edit("\"x-note\"", "\"mount_change\": {\"time\": 1, \"yawn\": 1}, \"x-n\""),
       "mount_change.yawn: unknown key"},
      {Edit("\"x-note\"", "\"drive\": {\"fps\": 0}, \"x-n\""),
       "drive.fps: must be a finite number > 0"},
      {Edit("\"x-note\"", "\"drive\": {\"ground_frame\": \"world\"}, \"x-n\""),
       "drive.ground_frame: expected one of \"vehicle\", \"road\""},
      {Edit("\"x-note\"",
            "\"drive\": {\"lateral_wander\": {\"amplitude\": 0.1, \"wavelength\": 0}}, \"x-n\""),
       "drive.lateral_wander.wavelength: must be a finite number > 0"},
      {Edit("\"x-note\"", "\"observation\": {\"situation\": \"f\"}, \"x-n\""),
       "observation.situation: expected one of \"a\", \"b\", \"c\", \"d\", \"e\""},
      {Edit("\"x-note\"", "\"observation\": {\"range\": [20, 2]}, \"x-n\""),
       "observation.range: must be [near, far] with near < far"},
      {Edit("\"x-note\"", "\"observation\": {\"points_per_line\": 1}, \"x-n\""),
       "observation.points_per_line: must be >= 2 without a vanishing point"},
      {Edit("\"x-note\"", "\"observation\": {\"lines\": {\"lanes\": [0, 1, 2]}}, \"x-n\""),
       "observation.lines.lanes: no line set is called \"lanes\""},
      {Edit("\"x-note\"", "\"observation\": {\"lines\": {\"track\": [0, 1, 5]}}, \"x-n\""),
       "observation.lines.track[2]: line index 5 is out of range"},
      {Edit("\"x-note\"",
            "\"observation\": {\"situation\": \"c\", \"lines\": {\"track\": [0, 1, 2]}}, \"x-n\""),
       "observation.lines.track: situation c observes exactly 2 lines per set, got 3"},
      {Edit("\"x-note\"", "\"road\": {\"type\": \"flat\", \"class\": \"C\"}, \"x-n\""),
       "road.class: only with \"type\": \"iso8608\""},
      {Edit("\"x-note\"", "\"road\": {\"type\": \"iso8608\", \"class\": \"Z\"}, \"x-n\""),
       "road.class: expected an ISO 8608 class"},
      {Edit("\"x-note\"",
            "\"road\": {\"type\": \"iso8608\", \"class\": \"C\", \"band\": [1, 0.1]}, \"x-n\""),
       "road.band: must be [min, max] cycles/m with 0 < min < max"},
      {Edit("\"x-note\"",
            "\"road\": {\"type\": \"iso8608\", \"class\": \"C\", \"length\": 10}, \"x-n\""),
       "road.length: must be at least 1 / band min"},
      {Edit("\"x-note\"",
            "\"road\": {\"type\": \"sinusoids\", \"sinusoids\": [{\"amplitude\": 0.01, "
            "\"wavelength\": -3}]}, \"x-n\""),
       "road.sinusoids[0].wavelength: must be a finite number > 0"},
      {Edit("\"x-note\"",
            "\"road\": {\"type\": \"sinusoids\", \"sinusoids\": [{\"amplitude\": 0.01, "
            "\"wavelength\": 3, \"track\": \"middle\"}]}, \"x-n\""),
       "road.sinusoids[0].track: expected one of \"both\", \"left\", \"right\""},
      {Edit("\"offsets\": [-1.22, 0, 1.22]",
            "\"offsets\": [-1.22, 0, 1.22], \"direction_deg\": 90"),
       "line_sets[0].direction_deg: drive.ground_frame \"vehicle\" needs every line set parallel "
       "to X"},
      {Edit("\"x-note\"", "\"checkerboard\": {\"pattern\": [9, 1]}, \"x-n\""),
       "checkerboard.pattern: needs at least 2 x 2 inner corners"},
      {Edit("\"x-note\"", "\"checkerboard\": {\"pattern\": [100000, 100000]}, \"x-n\""),
       "checkerboard.pattern: at most 1000 inner corners a side are simulated"},
      {Edit("\"x-note\"", "\"checkerboard\": {\"pattern\": [1000, 1000], \"views\": 11}, \"x-n\""),
       "checkerboard.views: 11 views of 1000 x 1000 corners make 11000000 corners; at most "
       "10000000"},
      {Edit("\"x-note\"", "\"seed\": -1, \"x-n\""), "seed: must be >= 0"},
      {Edit("\"x-note\"", "\"mount\": {}, \"x-n\""), "mount: duplicate key"},
      {"{\"format\": \"groundcal-scenario\", \"version\": 1, ", "invalid JSON"},
  };
  for (const Case& c : cases) {
    try {
      ReadText(c.text);
      ADD_FAILURE() << "accepted a bad scenario, expected: " << c.expected << "\n" << c.text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos)
          << "message: " << e.what() << "\nexpected to contain: " << c.expected;
      EXPECT_EQ(std::string(e.what()).rfind("test.json: ", 0), 0u) << e.what();
    }
  }
}

// The camera knocked at a given time: the frames from then on have the stepped mount as truth
// (flat road, no wander: the truth is the mount), the frames before it the mount.
TEST(ScenarioReaderTest, MountChangeStepsTheTruthFromItsTime) {
  Scenario s = ReadText(Edit("\"x-note\"",
                             "\"mount_change\": {\"time\": 0.5, \"pitch\": 1.5, \"roll\": -0.5, "
                             "\"height\": 0.02, \"yaw\": 0.25, \"lateral\": 0.1}, \"x-n\""));
  s.drive.fps = 10.0;
  s.drive.frames = 10;
  const Dataset d = Simulate(s);
  for (const Frame& f : d.frames) {
    const bool after = *f.time >= 0.5;
    EXPECT_NEAR(f.truth->pitch, after ? -8.5 : -10.0, 1e-9) << f.id;
    EXPECT_NEAR(f.truth->roll, after ? -0.5 : 0.0, 1e-9) << f.id;
    EXPECT_NEAR(f.truth->yaw, after ? 0.25 : 0.0, 1e-9) << f.id;
    EXPECT_NEAR(f.truth->height, after ? 0.62 : 0.6, 1e-9) << f.id;
    EXPECT_NEAR(f.truth->lateral, after ? 0.1 : 0.0, 1e-9) << f.id;
  }
  EXPECT_EQ(s.MountAt(0.49).pitch, -10.0);
  EXPECT_EQ(s.MountAt(0.5).pitch, -8.5);
}

TEST(ScenarioReaderTest, RefusesACheckerboardThatCannotBeSeen) {
  Scenario s = ReadText(kMinimalScenario);
  s.drive.frames = 1;
  CheckerboardOptions board;
  board.board_origin_on_ground = Eigen::Vector2d(-5.0, 0.0);  // behind the camera
  s.checkerboard = board;
  try {
    Simulate(s);
    ADD_FAILURE() << "placed a board behind the camera";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("checkerboard.board_origin_on_ground"), std::string::npos)
        << e.what();
  }
}

// A road whose profile moves the camera under the lines' plane Z = 0 (5 m sinusoids of 1 cm
// under a camera 0.6 m high) is refused, naming the frame, instead of giving a dataset whose
// truth the dataset reader refuses (truth.height must be > 0).
TEST(ScenarioReaderTest, RefusesARoadThatPutsTheCameraUnderTheGround) {
  Scenario s = ReadText(Edit("\"x-note\"",
                             "\"road\": {\"type\": \"sinusoids\", \"sinusoids\": [{\"amplitude\": "
                             "5, \"wavelength\": 0.01}]}, \"drive\": {\"speed\": 0.0123, "
                             "\"frames\": 20}, \"x-n\""));
  try {
    Simulate(s);
    ADD_FAILURE() << "simulated a camera under the ground";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("road: in frame "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("m under the ground plane"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace groundcal
