// The formats of groundcal track: a frame as one line of JSON (ReadFrameJson), a dataset file as
// the header of such frames (ReadDatasetHeaderFile), and one estimate per line
// (TrackEstimateJson).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/track_estimate.h"
#include "test_util.h"

namespace groundcal {
namespace {

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TrackIo, ReadsAFrameLineAsTheDatasetReaderReadsAFrame) {
  const Frame f =
      ReadFrameJson(R"({"id": "f1", "time": 0.5, "lines": [{"set": "lanes", "index": 1,)"
                    R"( "points": [[1, 2], [3, 4.5]]}], "lateral": 0.25})",
                    "<stdin>:7");
  EXPECT_EQ(f.id, "f1");
  EXPECT_EQ(*f.time, 0.5);
  ASSERT_EQ(f.lines.size(), 1u);
  EXPECT_EQ(f.lines[0].set, "lanes");
  EXPECT_EQ(f.lines[0].index, 1);
  EXPECT_EQ(f.lines[0].points[1].y(), 4.5);
  EXPECT_EQ(*f.lateral, 0.25);
}

TEST(TrackIo, RefusesABadFrameLineNamingTheLineAndThePath) {
  EXPECT_NE(
      Message([] { ReadFrameJson(R"({"id": "f1", "lines": [)", "<stdin>:3"); }).find("<stdin>:3"),
      std::string::npos);
  EXPECT_NE(Message([] { ReadFrameJson("[1, 2]", "<stdin>:4"); }).find("<stdin>:4"),
            std::string::npos);
  const std::string m = Message([] {
    ReadFrameJson(R"({"id": "f1", "lines": [{"set": "a", "index": "x", "points": []}]})",
                  "<stdin>:5");
  });
  EXPECT_NE(m.find("lines[0].index"), std::string::npos) << m;
  EXPECT_NE(Message([] {
              ReadFrameJson(R"({"id": "f1", "lines": [], "bogus": 1})", "s");
            }).find("bogus: unknown key"),
            std::string::npos);
}

TEST(TrackIo, ReadsADatasetHeaderWithoutFrames) {
  const std::string path = ::testing::TempDir() + "/header.json";
  {
    std::ofstream out(path);
    out << R"({"format": "groundcal-dataset", "version": 1,
      "camera": {"width": 640, "height": 480, "fx": 500, "fy": 500, "cx": 320, "cy": 240},
      "camera_position": {"x": 1.5},
      "line_sets": [{"name": "lanes", "offsets": [-1.75, 1.75, 5.25]}]})";
  }
  const Dataset d = ReadDatasetHeaderFile(path);
  EXPECT_TRUE(d.frames.empty());
  EXPECT_EQ(d.camera_x, 1.5);
  ASSERT_EQ(d.line_sets.size(), 1u);
  // A full dataset file reads as its header, too; a bad header is refused naming its path.
  {
    std::ofstream out(path);
    out << R"({"format": "groundcal-dataset", "version": 1,
      "camera": {"width": 640, "height": 480, "fx": 500, "fy": 500, "cx": 320, "cy": 240},
      "line_sets": [{"name": "lanes", "offsets": [-1.75, -1.75]}], "frames": []})";
  }
  const std::string m = Message([&] { ReadDatasetHeaderFile(path); });
  EXPECT_NE(m.find("line_sets[0].offsets[1]"), std::string::npos) << m;
}

TEST(TrackIo, WritesEveryKeyOfAnEstimateOnOneLine) {
  OnlineEstimate e;
  e.id = "000007";
  e.time = 0.35;
  e.used = true;
  e.pose = GroundPose{0.5, -6.0, 0.3, 1.3, 0.2, std::nullopt};
  e.sigma = GroundPose{0.01, 0.02, 0.03, 0.001, 0.002, std::nullopt};
  e.mount = GroundPose{0.4, -6.1, 0.2, 1.31, 0.21, std::nullopt};
  e.mount_sigma = GroundPose{0.0, 0.1, 0.2, 0.003, 0.0, std::nullopt};
  e.unobservable = {PoseParameter::kYaw, PoseParameter::kLateral};
  e.state = TrackState::kRecalibrating;
  e.state_reason = "the camera moved";
  e.progress = 12.5;
  e.frames_used = 3;
  e.latency_ms = std::nan("");
  const std::string line = TrackEstimateJson(e);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  for (const char* key :
       {"\"id\":\"000007\"", "\"time\":0.35", "\"used\":true", "\"pose\":{\"yaw\":0.5",
        "\"sigma\":{", "\"mount\":{", "\"mount_sigma\":{\"yaw\":null,\"pitch\":0.1",
        "\"lateral\":null}", "\"unobservable\":[\"yaw\",\"lateral\"]",
        "\"state\":\"recalibrating\"", "\"state_reason\":\"the camera moved\"", "\"progress\":12.5",
        "\"frames_used\":3", "\"latency_ms\":null"}) {
    EXPECT_NE(line.find(key), std::string::npos) << key << " in " << line;
  }
  EXPECT_EQ(line.find("\"reason\""), std::string::npos);  // only when not used
  OnlineEstimate unused;
  unused.id = "x";
  unused.reason = "frame x: no line observations";
  const std::string l2 = TrackEstimateJson(unused);
  for (const char* key : {"\"time\":null", "\"used\":false", "\"reason\":\"frame x: no line",
                          "\"pose\":null", "\"mount\":null", "\"state\":\"calibrating\""}) {
    EXPECT_NE(l2.find(key), std::string::npos) << key << " in " << l2;
  }
}

}  // namespace
}  // namespace groundcal
