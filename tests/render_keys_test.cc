// The scenario's `appearance` keys (datasets/README.md, "appearance"): read strictly, each error
// with its JSON path (src/sim/appearance.cc), and the shipped render scenarios read.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "groundcal/error.h"
#include "groundcal/simulator.h"
#include "test_util.h"

namespace groundcal {
namespace {

std::string RoadWith(const std::string& from, const std::string& to) {
  std::ifstream in(testing::SourcePath("datasets/scenarios/render_road.json"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

std::string ScenarioError(const std::string& text) {
  std::istringstream in(text);
  try {
    ReadScenario(in, "s.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(RenderScenarioKeysTest, ErrorsNameTheirPath) {
  const std::string unknown =
      ScenarioError(RoadWith("{\"dashed\": true, \"dash\": [3.0, 9.0]}", "{\"dashd\": true}"));
  EXPECT_EQ(unknown.rfind("s.json: appearance.markings.lanes.lines[1].dashd: unknown key", 0), 0u)
      << unknown;
  EXPECT_EQ(ScenarioError(RoadWith("\"blur_sigma\": 0.8", "\"blur_sigma\": -1")),
            "s.json: appearance.blur_sigma: must be a finite number >= 0, got -1.0");
  EXPECT_EQ(
      ScenarioError(RoadWith("\"lanes\": {\"marking_width\"", "\"lane\": {\"marking_width\"")),
      "s.json: appearance.markings.lane: names no line set of the scenario");
  EXPECT_EQ(
      ScenarioError(RoadWith("\"grey\": 225", "\"grey\": 300")),
      "s.json: appearance.markings.lanes.grey: a grey level must be within [0, 255], got 300.0");
  EXPECT_EQ(ScenarioError(RoadWith("\"format\": \"jpg\"", "\"format\": \"gif\"")),
            "s.json: appearance.format: expected one of \"png\", \"jpg\", got string \"gif\"");
  EXPECT_EQ(ScenarioError(RoadWith("\"blur_sigma\": 0.8",
                                   "\"blur_sigma\": 0.8, \"obstacles\": [{\"x\": [1, 2], "
                                   "\"y\": [0, 1], \"heigth\": 1}]"))
                .rfind("s.json: appearance.obstacles[0].height: missing required key", 0),
            0u);
  EXPECT_EQ(ScenarioError(RoadWith("\"blur_sigma\": 0.8",
                                   "\"blur_sigma\": 0.8, \"obstacles\": [{\"x\": [1, 2], "
                                   "\"y\": [0, 1], \"height\": 1, \"gray\": 3}]"))
                .rfind("s.json: appearance.obstacles[0].gray: unknown key", 0),
            0u);
  EXPECT_EQ(ScenarioError(RoadWith("\"blur_sigma\": 0.8",
                                   "\"blur_sigma\": 0.8, \"obstacles\": [{\"x\": [1, 2], "
                                   "\"y\": [0, 1], \"height\": 1}, {\"x\": [3, 3], "
                                   "\"y\": [0, 1], \"height\": 1}]")),
            "s.json: appearance.obstacles[1].x: needs [from, to] with from < to, got [3.0, 3.0]");
  EXPECT_EQ(ScenarioError(RoadWith("\"blur_sigma\": 0.8",
                                   "\"blur_sigma\": 0.8, \"obstacles\": [{\"x\": [1, 2], "
                                   "\"y\": [0, 1], \"height\": 0}]")),
            "s.json: appearance.obstacles[0].height: must be a finite number > 0, got 0.0");
  EXPECT_EQ(ScenarioError(RoadWith("\"blur_sigma\": 0.8",
                                   "\"blur_sigma\": 0.8, \"obstacles\": [{\"x\": [1, 2], "
                                   "\"y\": [0, 1], \"height\": 1, \"grey\": -1}]")),
            "s.json: appearance.obstacles[0].grey: a grey level must be within [0, 255], got -1.0");
  EXPECT_EQ(ScenarioError(RoadWith("\"lines\": [{}, ", "\"lines\": [{\"marking\": \"edge\"}, ")),
            "s.json: appearance.markings.lanes.lines[0].far_grey: missing: an edge needs the grey "
            "of the surface beyond it");
  EXPECT_EQ(ScenarioError(RoadWith("\"lines\": [{}, ", "\"lines\": [{\"far_grey\": 9}, ")),
            "s.json: appearance.markings.lanes.lines[0].far_grey: only an edge (\"marking\": "
            "\"edge\") has a surface beyond it");
  EXPECT_EQ(ScenarioError(RoadWith("{\"dashed\": true, \"dash\": [3.0, 9.0]}",
                                   "{\"dashed\": true, \"marking\": \"edge\", \"far_grey\": 9}")),
            "s.json: appearance.markings.lanes.lines[1].dashed: an edge is not dashed");
  EXPECT_EQ(ScenarioError(RoadWith("\"lines\": [{}, ",
                                   "\"lines\": [{\"marking\": \"edge\", "
                                   "\"far_grey\": 256}, ")),
            "s.json: appearance.markings.lanes.lines[0].far_grey: a grey level must be within "
            "[0, 255], got 256.0");
  EXPECT_EQ(ScenarioError(RoadWith("\"marking\": \"bright\", \"grey\": 225",
                                   "\"marking\": \"edge\", \"grey\": 225")),
            "s.json: appearance.markings.lanes.marking: \"edge\" is a property of one line (in "
            "lines[]), not of a set, as in a target");
  EXPECT_EQ(
      ScenarioError(RoadWith("\"blur_sigma\": 0.8",
                             "\"blur_sigma\": 0.8, \"curve\": {\"start\": 20, \"curvature\": 0}")),
      "s.json: appearance.curve.curvature: must be a finite number, not 0, within [-1, 1] "
      "1/m, got 0.0");
  EXPECT_EQ(ScenarioError(
                RoadWith("\"blur_sigma\": 0.8",
                         "\"blur_sigma\": 0.8, \"curve\": {\"start\": 20, \"curvature\": -0.2}")),
            "s.json: appearance.curve.curvature: the radius -5.0 m leaves the line at offset -5.25 "
            "of the set \"lanes\" less than 1 m from the centre");
  EXPECT_EQ(
      ScenarioError(RoadWith("\"blur_sigma\": 0.8",
                             "\"blur_sigma\": 0.8, \"curve\": {\"start\": 20, \"curvatur\": 0.01}"))
          .rfind("s.json: appearance.curve.curvature: missing required key", 0),
      0u);
  {
    std::string turned = RoadWith("{\"name\": \"lanes\", \"offsets\"",
                                  "{\"name\": \"lanes\", \"direction_deg\": 180, \"offsets\"");
    const std::string blur = "\"blur_sigma\": 0.8";
    turned.replace(turned.find(blur), blur.size(),
                   blur + ", \"curve\": {\"start\": 20, \"curvature\": 0.01}");
    EXPECT_EQ(ScenarioError(turned),
              "s.json: appearance.curve: bends the lines of sets at direction 0 only; the set "
              "\"lanes\" is at 180.0 deg");
  }
  EXPECT_EQ(ScenarioError(RoadWith("[{}, {\"dashed\"", "[{\"dashed\"")),
            "s.json: appearance.markings.lanes.lines: needs one entry per offset of the set (4), "
            "got 3");
}

TEST(RenderScenarioKeysTest, ShippedScenariosRead) {
  for (const char* name : {"render_road", "render_floor_grid", "render_track", "render_board",
                           "render_road_obstacle", "render_road_edge", "render_road_curve"}) {
    const Scenario s =
        ReadScenarioFile(testing::SourcePath(std::string("datasets/scenarios/") + name + ".json"));
    EXPECT_TRUE(s.appearance.has_value()) << name;
  }
}

}  // namespace
}  // namespace groundcal
