// Tests of the dataset reader and writer (dataset-format.md, "Dataset") and of the strict JSON
// helper they share with the other file readers.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../src/io/json_reader.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "test_util.h"

namespace groundcal {
namespace {

std::uint64_t Bits(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits;
}

// The example of dataset-format.md, as printed there.
const char kDocumentationExample[] = R"({
  "format": "groundcal-dataset",
  "version": 1,
  "camera": {
    "width": 640, "height": 480,
    "fx": 480.0, "fy": 480.0, "cx": 320.0, "cy": 240.0,
    "distortion": [0.0, 0.0, 0.0, 0.0, 0.0]
  },
  "camera_position": {"x": 0.0},
  "line_sets": [
    {
      "name": "lanes",
      "direction_deg": 0.0,
      "offsets": [-1.22, 0.0, 1.22],
      "offset_sigma": 0.002
    }
  ],
  "frames": [
    {
      "id": "000000",
      "time": 0.0,
      "lines": [
        {"set": "lanes", "index": 0, "points": [[101.5, 470.25], [180.0, 400.0]]},
        {"set": "lanes", "index": 1, "points": [[320.1, 479.0], [321.0, 300.2]]},
        {"set": "lanes", "index": 2, "points": [[560.0, 475.0], [470.5, 390.0]]}
      ],
      "vanishing_points": [{"set": "lanes", "point": [322.0, 160.0]}],
      "lateral": 0.3,
      "ground_points": [{"ground": [5.0, 1.22], "pixel": [150.0, 300.0]}],
      "truth": {"yaw": 1.0, "pitch": -10.0, "roll": 0.5, "height": 0.6, "lateral": 0.3}
    }
  ],
  "checkerboard": {
    "pattern": [9, 6],
    "square": 0.025,
    "reference_view": 0,
    "board_origin_on_ground": [2.0, 0.5],
    "views": [{"corners": [[100.0, 200.0]]}]
  }
})";

// Replaces the first occurrence of `from`; fails the test when there is none, so that a case
// cannot silently test the unchanged text.
std::string Replace(const std::string& text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "\"" << from << "\" is not in the text";
  if (at == std::string::npos) return text;
  return text.substr(0, at) + to + text.substr(at + from.size());
}

// The example with its (abbreviated) checkerboard view given all 9 x 6 corners.
std::string CompleteExample() {
  std::string corners;
  for (int row = 0; row < 6; ++row) {
    for (int column = 0; column < 9; ++column) {
      if (!corners.empty()) corners += ", ";
      corners += "[" + std::to_string(200 + 20 * column) + ".5, " + std::to_string(300 + 15 * row) +
                 ".25]";
    }
  }
  return Replace(kDocumentationExample, "[[100.0, 200.0]]", "[" + corners + "]");
}

Dataset ReadText(const std::string& text, const std::string& source = "test.json") {
  std::istringstream in(text);
  return ReadDataset(in, source);
}

std::string WriteText(const Dataset& dataset) {
  std::ostringstream out;
  WriteDataset(dataset, out);
  return out.str();
}

// A small valid dataset with every optional part, that the malformed cases below edit. Every
// string that a case replaces occurs in it once (or the case means the first occurrence).
const char kBase[] = R"({
  "format": "groundcal-dataset",
  "version": 1,
  "camera": {"width": 640, "height": 480, "fx": 480.0, "fy": 470.0, "cx": 320.0, "cy": 240.0,
             "distortion": [0.01, -0.02, 0.001, 0.002, 0.003]},
  "camera_position": {"x": 0.5},
  "line_sets": [
    {"name": "lanes", "direction_deg": 0.0, "offsets": [-1.22, 0.0, 1.22], "offset_sigma": 0.002},
    {"name": "stops", "direction_deg": 90.0, "offsets": [4.0, 8.0]}
  ],
  "frames": [
    {"id": "f0", "time": 0.0,
     "lines": [
       {"set": "lanes", "index": 0, "points": [[101.5, 470.25], [180.0, 400.0]]},
       {"set": "lanes", "index": 1, "points": [[320.1, 479.0], [321.0, 300.2]]},
       {"set": "lanes", "index": 2, "points": [[560.0, 475.0], [470.5, 390.0]]}
     ],
     "vanishing_points": [{"set": "lanes", "point": [322.0, 160.0]}],
     "lateral": 0.3,
     "ground_points": [{"ground": [5.0, 1.22], "pixel": [150.0, 300.0]}],
     "truth": {"yaw": 1.0, "pitch": -10.0, "roll": 0.5, "height": 0.6, "lateral": 0.3}},
    {"id": "f1", "time": 0.1,
     "lines": [
       {"set": "lanes", "index": 0, "points": [[102.5, 471.0], [181.0, 401.0]]},
       {"set": "lanes", "index": 1, "points": [[321.1, 478.0], [322.0, 301.2]]}
     ]}
  ],
  "checkerboard": {"pattern": [2, 2], "square": 0.025, "reference_view": 0,
                   "board_origin_on_ground": [2.0, 0.5],
                   "views": [{"corners": [[100.0, 200.0], [120.0, 200.0], [100.0, 220.0], [120.0, 220.0]]}]}
})";

// ---- valid files ---------------------------------------------------------------------------

TEST(DatasetIo, DocumentationExampleParses) {
  const Dataset dataset = ReadText(CompleteExample());
  EXPECT_EQ(dataset.camera.width, 640);
  EXPECT_EQ(dataset.camera.height, 480);
  EXPECT_EQ(dataset.camera.fx, 480.0);
  EXPECT_EQ(dataset.camera.cy, 240.0);
  EXPECT_EQ(dataset.camera.distortion.size(), 5u);
  EXPECT_EQ(dataset.camera_x, 0.0);
  ASSERT_EQ(dataset.line_sets.size(), 1u);
  EXPECT_EQ(dataset.line_sets[0].name, "lanes");
  EXPECT_EQ(dataset.line_sets[0].offsets, (std::vector<double>{-1.22, 0.0, 1.22}));
  EXPECT_EQ(dataset.line_sets[0].offset_sigma, 0.002);
  ASSERT_EQ(dataset.frames.size(), 1u);
  const Frame& frame = dataset.frames[0];
  EXPECT_EQ(frame.id, "000000");
  EXPECT_EQ(frame.time, 0.0);
  ASSERT_EQ(frame.lines.size(), 3u);
  EXPECT_EQ(frame.lines[2].index, 2);
  ASSERT_EQ(frame.lines[0].points.size(), 2u);
  EXPECT_EQ(frame.lines[0].points[0], Eigen::Vector2d(101.5, 470.25));
  ASSERT_EQ(frame.vanishing_points.size(), 1u);
  EXPECT_EQ(frame.vanishing_points[0].point, Eigen::Vector2d(322.0, 160.0));
  EXPECT_EQ(frame.lateral, 0.3);
  ASSERT_EQ(frame.ground_points.size(), 1u);
  EXPECT_EQ(frame.ground_points[0].ground, Eigen::Vector2d(5.0, 1.22));
  ASSERT_TRUE(frame.truth.has_value());
  EXPECT_EQ(frame.truth->pitch, -10.0);  // degrees, as in the file
  EXPECT_EQ(frame.truth->height, 0.6);
  EXPECT_FALSE(frame.truth->x.has_value());
  ASSERT_TRUE(dataset.checkerboard.has_value());
  EXPECT_EQ(dataset.checkerboard->columns, 9);
  EXPECT_EQ(dataset.checkerboard->rows, 6);
  ASSERT_EQ(dataset.checkerboard->views.size(), 1u);
  EXPECT_EQ(dataset.checkerboard->views[0].size(), 54u);
  EXPECT_EQ(dataset.checkerboard->board_origin_on_ground, Eigen::Vector2d(2.0, 0.5));
  ASSERT_NE(dataset.FindLineSet("lanes"), nullptr);
  EXPECT_EQ(dataset.FindLineSet("lanes")->name, "lanes");
  EXPECT_EQ(dataset.FindLineSet("stops"), nullptr);
}

// The documentation abbreviates the checkerboard view to one corner; a 9 x 6 pattern needs 54.
TEST(DatasetIo, DocumentationExampleAsPrintedHasTooFewCorners) {
  try {
    ReadText(kDocumentationExample);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "test.json: checkerboard.views[0].corners: expected 54 corners "
                 "(pattern 9 x 6), got 1");
  }
}

TEST(DatasetIo, BaseOfTheMalformedCasesIsValid) {
  const Dataset dataset = ReadText(kBase);
  EXPECT_EQ(dataset.camera_x, 0.5);
  EXPECT_EQ(dataset.line_sets[1].direction_deg, 90.0);
  EXPECT_EQ(dataset.line_sets[1].offset_sigma, 0.0);  // the default
  EXPECT_EQ(dataset.frames.size(), 2u);
  EXPECT_FALSE(dataset.frames[1].lateral.has_value());
  EXPECT_FALSE(dataset.frames[1].truth.has_value());
}

TEST(DatasetIo, GoodFileOfTheShellTestParses) {
  const Dataset dataset = ReadDatasetFile(GROUNDCAL_SOURCE_DIR "/tests/data/good/minimal.json");
  ASSERT_EQ(dataset.frames.size(), 1u);
  EXPECT_EQ(dataset.frames[0].lines.size(), 3u);
}

TEST(DatasetIo, OptionalPartsMayBeMissing) {
  const Dataset dataset = ReadText(R"({
    "format": "groundcal-dataset", "version": 1,
    "camera": {"width": 64, "height": 48, "fx": 50, "fy": 50, "cx": 32, "cy": 24},
    "line_sets": [{"name": "a", "offsets": [0, 1]}],
    "frames": [{"id": "only", "lines": []}]
  })");
  EXPECT_TRUE(dataset.camera.distortion.empty());
  EXPECT_EQ(dataset.camera.fx, 50.0);  // integers are numbers too
  EXPECT_EQ(dataset.camera_x, 0.0);
  EXPECT_EQ(dataset.line_sets[0].direction_deg, 0.0);
  EXPECT_EQ(dataset.line_sets[0].offset_sigma, 0.0);
  EXPECT_FALSE(dataset.frames[0].time.has_value());
  EXPECT_FALSE(dataset.checkerboard.has_value());
}

// A marking's edges as one group: read, numbered (listed groups first, then each line alone),
// written back, and checked against the set's lines.
TEST(DatasetIo, OffsetGroupsRoundTripAndAreChecked) {
  const auto with_groups = [](const std::string& groups) {
    return R"({
      "format": "groundcal-dataset", "version": 1,
      "camera": {"width": 64, "height": 48, "fx": 50, "fy": 50, "cx": 32, "cy": 24},
      "line_sets": [{"name": "a", "offsets": [-1.8, -1.7, 1.7, 1.8, 5], "offset_sigma": 0.01,
                     "offset_groups": )" +
           groups + R"(}],
      "frames": [{"id": "only", "lines": []}]
    })";
  };
  const Dataset d = ReadText(with_groups("[[2, 3], [0, 1]]"));
  ASSERT_EQ(d.line_sets[0].offset_groups.size(), 2u);
  EXPECT_EQ(d.line_sets[0].GroupOfLines(), (std::vector<int>{1, 1, 0, 0, 2}));
  EXPECT_EQ(d.line_sets[0].GroupCount(), 3);
  const std::string text = WriteText(d);
  EXPECT_NE(text.find("\"offset_groups\""), std::string::npos) << text;
  EXPECT_EQ(ReadText(text).line_sets[0].offset_groups, d.line_sets[0].offset_groups);
  EXPECT_EQ(WriteText(ReadText(text)), text);
  // Without groups every line is its own.
  LineSet alone = d.line_sets[0];
  alone.offset_groups.clear();
  EXPECT_EQ(alone.GroupOfLines(), (std::vector<int>{0, 1, 2, 3, 4}));
  const std::pair<const char*, const char*> bad[] = {
      {"[[0, 5]]", "line_sets[0].offset_groups[0][1]: line 5 is not a line of the set (0..4)"},
      {"[[0, 1], [1, 2]]", "line_sets[0].offset_groups[1][0]: line 1 is also in offset_groups[0]"},
      {"[[3]]", "line_sets[0].offset_groups[0]"},
      {"[[0, 1.5]]", "offset_groups[0][1]"},
      {"[0, 1]", "offset_groups[0]"},
  };
  for (const auto& [groups, message] : bad) {
    try {
      ReadText(with_groups(groups));
      ADD_FAILURE() << groups << " was read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos)
          << groups << ": " << e.what();
    }
  }
}

TEST(DatasetIo, UserKeysStartingWithXAreAcceptedEverywhere) {
  std::string text = Replace(kBase, R"("version": 1,)", R"("version": 1, "x-note": {"any": [1]},)");
  text = Replace(text, R"("width": 640,)", R"("width": 640, "x-serial": "A123",)");
  text = Replace(text, R"("id": "f0",)", R"("id": "f0", "x-weather": "rain",)");
  text = Replace(text, R"("set": "lanes", "index": 1,)",
                 R"("set": "lanes", "x-score": 0.9, "index": 1,)");
  text = Replace(text, R"("height": 0.6,)", R"("height": 0.6, "x-source": "gnss",)");
  text = Replace(text, R"("square": 0.025,)", R"("square": 0.025, "x-": null,)");
  EXPECT_NO_THROW(ReadText(text));
}

TEST(DatasetIo, PixelsMayLieOneImageSizeOutside) {
  // i in [-width, 2 width], j in [-height, 2 height]: the limits themselves are allowed.
  std::string text = Replace(kBase, "[101.5, 470.25]", "[-640, 960]");
  text = Replace(text, "[180.0, 400.0]", "[1280, -480]");
  EXPECT_NO_THROW(ReadText(text));
  // A vanishing point may lie far away (lines nearly parallel to the image plane).
  EXPECT_NO_THROW(ReadText(Replace(kBase, "[322.0, 160.0]", "[322.0, -999000.0]")));
}

TEST(DatasetIo, OnePointLineIsEnoughWithAVanishingPoint) {
  const Dataset dataset =
      ReadText(Replace(kBase, "[[101.5, 470.25], [180.0, 400.0]]", "[[101.5, 470.25]]"));
  EXPECT_EQ(dataset.frames[0].lines[0].points.size(), 1u);
}

TEST(DatasetIo, EqualTimesAreNonDecreasing) {
  EXPECT_NO_THROW(ReadText(Replace(kBase, R"("time": 0.1,)", R"("time": 0.0,)")));
}

TEST(DatasetIo, ReadDatasetFileNamesTheFile) {
  try {
    ReadDatasetFile("/nonexistent/groundcal/d.json");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/groundcal/d.json: cannot open"),
              std::string::npos)
        << e.what();
  }
  const std::string path = ::testing::TempDir() + "/dataset_io_test_bad.json";
  {
    std::ofstream out(path);
    out << Replace(kBase, R"("index": 2,)", R"("index": 5,)");
  }
  try {
    ReadDatasetFile(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": frames[0].lines[2].index: ", 0), 0u)
        << e.what();
  }
}

// ---- writing and round trips ---------------------------------------------------------------

// Every number of a dataset in a fixed order, to compare bit for bit.
std::vector<double> Numbers(const Dataset& d) {
  std::vector<double> n = {static_cast<double>(d.camera.width),
                           static_cast<double>(d.camera.height),
                           d.camera.fx,
                           d.camera.fy,
                           d.camera.cx,
                           d.camera.cy,
                           d.camera_x};
  n.insert(n.end(), d.camera.distortion.begin(), d.camera.distortion.end());
  auto pose = [&n](const GroundPose& p) {
    n.insert(n.end(), {p.yaw, p.pitch, p.roll, p.height, p.lateral, p.x.value_or(-12345.0)});
  };
  for (const LineSet& s : d.line_sets) {
    n.push_back(s.direction_deg);
    n.insert(n.end(), s.offsets.begin(), s.offsets.end());
    n.push_back(s.offset_sigma);
  }
  for (const Frame& f : d.frames) {
    n.push_back(f.time.value_or(-12345.0));
    for (const LineObservation& l : f.lines) {
      n.push_back(l.index);
      for (const Eigen::Vector2d& p : l.points) n.insert(n.end(), {p.x(), p.y()});
    }
    for (const auto& v : f.vanishing_points) n.insert(n.end(), {v.point.x(), v.point.y()});
    n.push_back(f.lateral.value_or(-12345.0));
    for (const auto& g : f.ground_points) {
      n.insert(n.end(), {g.ground.x(), g.ground.y(), g.pixel.x(), g.pixel.y()});
    }
    if (f.truth) pose(*f.truth);
  }
  if (d.checkerboard) {
    const Checkerboard& b = *d.checkerboard;
    n.insert(n.end(), {static_cast<double>(b.columns), static_cast<double>(b.rows), b.square,
                       static_cast<double>(b.reference_view), b.board_origin_on_ground.x(),
                       b.board_origin_on_ground.y()});
    for (const auto& view : b.views) {
      for (const Eigen::Vector2d& p : view) n.insert(n.end(), {p.x(), p.y()});
    }
  }
  return n;
}

void ExpectSameBits(const Dataset& a, const Dataset& b) {
  const std::vector<double> na = Numbers(a), nb = Numbers(b);
  ASSERT_EQ(na.size(), nb.size());
  for (std::size_t k = 0; k < na.size(); ++k) {
    EXPECT_EQ(Bits(na[k]), Bits(nb[k])) << "number " << k << ": " << na[k] << " vs " << nb[k];
  }
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t k = 0; k < a.frames.size(); ++k) {
    EXPECT_EQ(a.frames[k].id, b.frames[k].id);
    EXPECT_EQ(a.frames[k].time.has_value(), b.frames[k].time.has_value());
    EXPECT_EQ(a.frames[k].lateral.has_value(), b.frames[k].lateral.has_value());
    EXPECT_EQ(a.frames[k].truth.has_value(), b.frames[k].truth.has_value());
    ASSERT_EQ(a.frames[k].lines.size(), b.frames[k].lines.size());
    for (std::size_t j = 0; j < a.frames[k].lines.size(); ++j) {
      EXPECT_EQ(a.frames[k].lines[j].set, b.frames[k].lines[j].set);
    }
  }
}

// Doubles whose decimal form is easy to get wrong.
const std::vector<double> kAwkward = {0.1,
                                      1.0 / 3.0,
                                      -2.0 / 3.0,
                                      1e-300,
                                      -0.0,
                                      5e-324,  // the smallest subnormal
                                      DBL_MIN,
                                      DBL_MAX,
                                      -DBL_MAX,
                                      0.30000000000000004,
                                      1e23,
                                      4.35,
                                      3.141592653589793,
                                      std::nextafter(1.0, 2.0),
                                      9007199254740993.0,
                                      123456789.123456789};

Dataset AwkwardDataset() {
  Dataset d = ReadText(CompleteExample());
  d.camera.fx = 1.0 / 3.0 * 1000.0;
  d.camera.fy = 0.1 * 4700.0;
  d.camera.cx = -0.0;
  d.camera.cy = 1e-300;
  // A valid lens (Check: one to one over the image, sensor tilt within 45 deg).
  d.camera.distortion = {
      0.1,   -0.0,    1e-300,  5e-324, 1.0 / 3.0, 1.0 / 7.0,  2.0 / 3.0,
      1e-17, DBL_MIN, 2.5e-10, 1e-5,   -7e-8,     -2.0 / 3.0, 0.30000000000000004};
  d.camera_x = -0.0;
  d.line_sets[0].direction_deg = 1.0 / 3.0;
  // The offsets of a set lie at least kMinOffsetSeparation apart: of the tiny numbers (1e-300,
  // 5e-324, DBL_MIN, -0.0), which the distortion and the points hold, only -0.0 is an offset.
  // Ground lengths lie within kMaxGroundDistance and a truth's angles within ±360 deg (pitch
  // ±90): the huge ones (DBL_MAX, 1e23, ...) are the times'.
  d.line_sets[0].offsets.clear();
  for (const double o : kAwkward) {
    if (std::abs(o) >= kMinOffsetSeparation && std::abs(o) <= kMaxGroundDistance) {
      d.line_sets[0].offsets.push_back(o);
    }
  }
  d.line_sets[0].offsets.push_back(-0.0);
  d.line_sets[0].offset_sigma = 5e-324;
  Frame& f = d.frames[0];
  f.time = -DBL_MAX;
  f.lateral = -0.0;
  f.lines[0].points = {{0.1, 1.0 / 3.0},
                       {-0.0, 1e-300},
                       {639.99999999999989, 479.00000000000006},
                       {-640.0, 960.0},
                       {2.0 / 3.0 * 100.0, 5e-324}};
  f.vanishing_points[0].point = {1000000.1, -999999.9};
  f.ground_points[0].ground = {std::nextafter(kMaxGroundDistance, 0.0), -kMaxGroundDistance};
  f.truth->yaw = 1.0 / 3.0;
  f.truth->pitch = -0.0;
  f.truth->roll = -359.99999999999994;
  f.truth->height = 5e-324;
  f.truth->lateral = 0.1;
  f.truth->x = -1e-300;
  Frame second = f;
  second.id = "second";
  second.time = 1e23;
  second.truth.reset();
  second.lateral.reset();
  second.vanishing_points.clear();
  second.ground_points.clear();
  second.lines.resize(1);
  d.frames.push_back(second);
  Frame third = second;
  third.id = "third, no time";
  third.time.reset();
  d.frames.push_back(third);
  d.checkerboard->square = 1.0 / 3.0;
  d.checkerboard->board_origin_on_ground = {-0.0, 1e-300};
  return d;
}

TEST(DatasetIo, RoundTripIsBitForBit) {
  const Dataset original = AwkwardDataset();
  const std::string text = WriteText(original);
  const Dataset read = ReadText(text);
  ExpectSameBits(original, read);
  EXPECT_EQ(WriteText(read), text);  // and the text is reproduced too
  EXPECT_TRUE(std::signbit(read.camera_x));
  EXPECT_TRUE(std::signbit(*read.frames[0].lateral));
  EXPECT_EQ(read.frames[0].truth->height, 5e-324);
}

// The frame-by-frame writer (simulate's) gives WriteDataset's text byte for byte, checks each
// frame before it writes it, and refuses to finish a dataset without frames.
TEST(DatasetWriter, WritesWhatWriteDatasetWritesFrameByFrame) {
  const Dataset d = ReadDatasetFile(testing::SourcePath("datasets/examples/paper_track.json"));
  ASSERT_GT(d.frames.size(), 10u);
  ASSERT_TRUE(d.checkerboard.has_value());
  Dataset header = d;
  header.frames.clear();
  std::ostringstream streamed;
  DatasetWriter writer(header, streamed, "track.json");
  for (const Frame& frame : d.frames) writer.Add(frame);
  EXPECT_EQ(writer.frames(), d.frames.size());
  writer.Finish();
  EXPECT_EQ(streamed.str(), WriteText(d));
  ExpectSameBits(d, ReadText(streamed.str()));

  std::ostringstream bad_out;
  DatasetWriter bad(header, bad_out, "track.json");
  bad.Add(d.frames[0]);
  Frame broken = d.frames[1];
  broken.truth->height = -1.0;
  try {
    bad.Add(broken);
    FAIL() << "a frame with a negative height was written";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("track.json: frames[1].truth.height: ", 0), 0u)
        << e.what();
  }
  try {
    bad.Add(d.frames[0]);  // the same id again: checked as frames[1], the refused one not counted
    FAIL() << "a repeated frame id was written";
  } catch (const InputError& e) {
    EXPECT_EQ(
        std::string(e.what()),
        "track.json: frames[1].id: frame id \"000000\" is also frames[0]: ids must be unique");
  }
  bad.Add(d.frames[1]);
  bad.Finish();
  Dataset two = d;
  two.frames.resize(2);
  EXPECT_EQ(bad_out.str(), WriteText(two));
  std::ostringstream empty_out;
  DatasetWriter empty(header, empty_out);
  EXPECT_THROW(empty.Finish(), InputError);
}

TEST(DatasetIo, DocumentationExampleRoundTrips) {
  const Dataset original = ReadText(CompleteExample());
  const std::string text = WriteText(original);
  ExpectSameBits(original, ReadText(text));
  // Readable output: the format first, short arrays on one line, shortest decimal forms.
  EXPECT_EQ(text.rfind("{\n  \"format\": \"groundcal-dataset\",\n  \"version\": 1,\n", 0), 0u)
      << text;
  EXPECT_NE(text.find("\"offsets\": [-1.22, 0.0, 1.22]"), std::string::npos) << text;
  EXPECT_NE(text.find("[101.5, 470.25]"), std::string::npos) << text;
}

TEST(DatasetIo, WriterOmitsAbsentOptionalParts) {
  Dataset d;
  d.camera.width = 64;
  d.camera.height = 48;
  d.camera.fx = d.camera.fy = 50.0;
  d.line_sets.push_back({"a", 0.0, {0.0, 1.0}, 0.0, {}});
  Frame frame;
  frame.id = "0";
  frame.lines.push_back({"a", 1, {{1.0, 2.0}, {3.0, 4.0}}});
  d.frames.push_back(frame);
  const std::string text = WriteText(d);
  for (const char* key : {"distortion", "camera_position", "time", "vanishing_points", "lateral",
                          "ground_points", "truth", "checkerboard", "\"x\"", "offset_groups"}) {
    EXPECT_EQ(text.find(key), std::string::npos) << key << " in\n" << text;
  }
  ExpectSameBits(d, ReadText(text));
  d.camera_x = -0.0;  // a negative zero is a value of its own
  EXPECT_NE(WriteText(d).find("\"camera_position\": {\"x\": -0.0}"), std::string::npos);
}

TEST(DatasetIo, WriterRefusesNonFiniteNumbers) {
  struct Case {
    void (*edit)(Dataset*);
    const char* path;
  };
  const Case cases[] = {
      {[](Dataset* d) { d->camera.fx = std::nan(""); }, "camera.fx"},
      {[](Dataset* d) { d->camera.distortion[4] = INFINITY; }, "camera.distortion[4]"},
      {[](Dataset* d) { d->camera_x = -INFINITY; }, "camera_position.x"},
      {[](Dataset* d) { d->line_sets[0].offsets[1] = NAN; }, "line_sets[0].offsets[1]"},
      {[](Dataset* d) { d->frames[0].time = NAN; }, "frames[0].time"},
      {[](Dataset* d) { d->frames[0].lines[2].points[1].y() = INFINITY; },
       "frames[0].lines[2].points[1][1]"},
      {[](Dataset* d) { d->frames[0].vanishing_points[0].point.x() = NAN; },
       "frames[0].vanishing_points[0].point[0]"},
      {[](Dataset* d) { d->frames[0].ground_points[0].ground.x() = NAN; },
       "frames[0].ground_points[0].ground[0]"},
      {[](Dataset* d) { d->frames[0].truth->roll = NAN; }, "frames[0].truth.roll"},
      {[](Dataset* d) { d->frames[0].truth->x = INFINITY; }, "frames[0].truth.x"},
      {[](Dataset* d) { d->checkerboard->views[0][53].x() = NAN; },
       "checkerboard.views[0].corners[53][0]"},
  };
  for (const Case& c : cases) {
    Dataset d = ReadText(CompleteExample());
    c.edit(&d);
    std::ostringstream out;
    try {
      WriteDataset(d, out);
      ADD_FAILURE() << c.path << ": expected Error";
    } catch (const InputError& e) {
      ADD_FAILURE() << c.path << ": an InputError, not a plain Error: " << e.what();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(c.path), std::string::npos) << e.what();
    }
    EXPECT_TRUE(out.str().empty()) << "nothing is written when a number is not finite";
  }
  Dataset d = ReadText(CompleteExample());
  d.frames[0].truth->height = NAN;
  const std::string path = ::testing::TempDir() + "/dataset_io_test_nan.json";
  EXPECT_THROW(WriteDatasetFile(d, path), Error);
}

TEST(DatasetIo, FileRoundTrip) {
  const Dataset original = AwkwardDataset();
  const std::string path = ::testing::TempDir() + "/dataset_io_test_round_trip.json";
  WriteDatasetFile(original, path);
  ExpectSameBits(original, ReadDatasetFile(path));
  EXPECT_THROW(WriteDatasetFile(original, "/nonexistent/groundcal/out.json"), Error);
}

// nlohmann prints doubles with the shortest decimal form that reads back to the same double;
// the bit-for-bit promise of the file format rests on it, so check it on random bit patterns
// (every exponent, subnormals included) through the library's own parser.
TEST(DatasetIo, NlohmannDoublesReadBackBitForBit) {
  std::mt19937_64 rng(20240611);
  int checked = 0;
  for (int k = 0; k < 200000; ++k) {
    const std::uint64_t bits = rng();
    double value = 0.0;
    std::memcpy(&value, &bits, sizeof(value));
    if (!std::isfinite(value)) continue;
    const std::string text = internal::Json(value).dump();
    const internal::Json back = internal::ParseJson(text, "number");
    ASSERT_TRUE(back.is_number_float()) << text;
    ASSERT_EQ(Bits(back.get<double>()), bits) << text;
    ++checked;
  }
  for (const double value : kAwkward) {
    const internal::Json back = internal::ParseJson(internal::Json(value).dump(), "number");
    EXPECT_EQ(Bits(back.get<double>()), Bits(value)) << internal::Json(value).dump();
  }
  EXPECT_GT(checked, 190000);
  EXPECT_EQ(internal::Json(0.1).dump(), "0.1");
  EXPECT_EQ(internal::Json(-0.0).dump(), "-0.0");
  EXPECT_EQ(internal::Json(1e-300).dump(), "1e-300");
}

// ---- malformed datasets --------------------------------------------------------------------

struct Malformed {
  const char* name;
  std::string text;
  const char* expected;  // a substring of the message: the JSON path, and often what is wrong
};

std::vector<Malformed> MalformedCases() {
  const std::string base = kBase;
  auto edit = [&base](const std::string& from, const std::string& to) {
    return Replace(base, from, to);
  };
  return {
      // Syntax.
      {"empty input", "", "test.json: (root): invalid JSON at line 1, column 1"},
      {"truncated", base.substr(0, base.find("\"vanishing_points\": [") + 21),
       "frames[0].vanishing_points[0]: invalid JSON at line 18, column 27"},
      {"truncated after a comma", "{\"format\": \"groundcal-dataset\",", "(root): invalid JSON"},
      {"missing comma", edit("\"fx\": 480.0,", "\"fx\": 480.0"), "camera: invalid JSON at line 4"},
      {"NaN literal", edit("[101.5, 470.25]", "[NaN, 470.25]"),
       "frames[0].lines[0].points[0][0]: invalid JSON at line 14, column 49"},
      {"comment", edit("\"version\": 1,", "\"version\": 1, // one"), "(root): invalid JSON"},
      {"trailing text", base + " {}", "(root): invalid JSON at line 31, column 3"},
      {"duplicate key", edit("\"fy\": 470.0,", "\"fy\": 470.0, \"fx\": 1.0,"),
       "camera.fx: duplicate key"},
      {"overflowing number", edit("[101.5, 470.25]", "[1e400, 470.25]"),
       "frames[0].lines[0].points[0][0]: invalid JSON at line 14, column 53: number overflow"},
      {"overflowing integer",
       edit("\"offsets\": [4.0, 8.0]", "\"offsets\": [4, 1" + std::string(400, '0') + "]"),
       "line_sets[1].offsets[1]: invalid JSON"},
      {"not an object", "[1, 2]", "(root): expected an object, got an array of 2 elements"},
      // Format and version.
      {"wrong format", edit("groundcal-dataset", "groundcal-result"),
       "format: expected \"groundcal-dataset\", got string \"groundcal-result\""},
      {"missing format", edit("\"format\": \"groundcal-dataset\",", ""),
       "format: missing required key"},
      {"wrong version", edit("\"version\": 1", "\"version\": 2"), "version: unsupported version 2"},
      {"version as string", edit("\"version\": 1", "\"version\": \"1\""),
       "version: expected an integer, got string \"1\""},
      {"unknown top-level key", edit("\"version\": 1,", "\"version\": 1, \"comment\": \"hi\","),
       "test.json: comment: unknown key"},
      // Camera.
      {"missing camera", edit("\"camera\": {", "\"kamera\": {"), "camera: missing required key"},
      {"zero width", edit("\"width\": 640", "\"width\": 0"),
       "camera.width: must be a positive integer"},
      {"fractional width", edit("\"width\": 640", "\"width\": 640.5"),
       "camera.width: expected an integer, got number 640.5"},
      {"huge width", edit("\"width\": 640", "\"width\": 10000000000"),
       "camera.width: integer 10000000000 is out of range"},
      {"negative fy", edit("\"fy\": 470.0", "\"fy\": -470.0"), "camera.fy: must be > 0"},
      {"NaN as a string", edit("\"cx\": 320.0", "\"cx\": \"NaN\""),
       "camera.cx: expected a number, got string \"NaN\""},
      {"null cy", edit("\"cy\": 240.0", "\"cy\": null"), "camera.cy: expected a number, got null"},
      {"bad distortion count", edit("0.001, 0.002, 0.003]", "0.001]"),
       "camera.distortion: expected 0, 4, 5, 8, 12 or 14"},
      // Camera plausibility (CameraIntrinsics::Check).
      {"focal length 1e-6 px", edit("\"fx\": 480.0", "\"fx\": 1e-6"),
       "camera.fx: 1e-06 px is implausible: it gives a field of view of 180 deg across the "
       "640x480 image's longer side; the limits are 1 to 179 deg (fx from 2.793 to 36668 px)"},
      {"focal length 1e6 px", edit("\"fy\": 470.0", "\"fy\": 1e6"),
       "camera.fy: 1000000.0 px is implausible: it gives a field of view of 0.03667 deg"},
      {"pixels 10 times taller than wide", edit("\"fy\": 470.0", "\"fy\": 48.0"),
       "camera.fy: fx / fy = 10 is implausible"},
      {"principal point far outside", edit("\"cx\": 320.0", "\"cx\": 1e5"),
       "camera.cx: 100000.0 puts the principal point too far outside the 640x480 image "
       "(allowed: cx in [-640, 1280])"},
      {"image of a million pixels per side", edit("\"width\": 640", "\"width\": 1000000"),
       "camera.width: 1000000 pixels is implausible: at most 100000 per side"},
      {"distortion that folds inside the image",
       edit("[0.01, -0.02, 0.001, 0.002, 0.003]", "[-0.6, 0.0, 0.0, 0.0, 0.0]"),
       "camera.distortion: the distortion folds back"},
      {"sensor tilted by 60 deg",
       edit("[0.01, -0.02, 0.001, 0.002, 0.003]",
            "[0.01, -0.02, 0.001, 0.002, 0.003, 0, 0, 0, 0, 0, 0, 0, 1.05, 0]"),
       "camera.distortion[12]: tau_x = 1.05 rad (60.16 deg) is an implausible sensor tilt"},
      {"distortion not a number", edit("0.001, 0.002", "true, 0.002"),
       "camera.distortion[2]: expected a number"},
      {"unknown camera key", edit("\"cy\": 240.0,", "\"cy\": 240.0, \"skew\": 0,"),
       "camera.skew: unknown key"},
      {"camera_position key", edit("{\"x\": 0.5}", "{\"y\": 0.5}"),
       "camera_position.y: unknown key"},
      // Line sets.
      {"no line sets", edit("\"line_sets\": [", "\"line_sets\": [], \"x-old\": ["),
       "line_sets: expected an array of at least 1 element, got 0"},
      {"duplicate set name", edit("\"name\": \"stops\"", "\"name\": \"lanes\""),
       "line_sets[1].name: line set \"lanes\" is also line_sets[0]"},
      {"empty set name", edit("\"name\": \"stops\"", "\"name\": \"\""),
       "line_sets[1].name: must not be empty"},
      {"one offset", edit("[4.0, 8.0]", "[4.0]"),
       "line_sets[1].offsets: expected an array of at least 2 elements, got 1"},
      {"offsets not distinct", edit("[-1.22, 0.0, 1.22]", "[-1.22, 0.0, -1.22]"),
       "line_sets[0].offsets[2]: offset -1.22 is also offsets[0]"},
      {"zero and minus zero", edit("[4.0, 8.0]", "[0.0, -0.0]"), "line_sets[1].offsets[1]"},
      {"offsets 1e-12 m apart", edit("[4.0, 8.0]", "[0.0, 1e-12]"),
       "line_sets[1].offsets[1]: offset 1e-12 is 1e-12 m from offsets[0] (0.0): offsets of one "
       "set must be at least 0.001 m apart"},
      {"offsets 0.9 mm apart, the closer pair reported",
       edit("[-1.22, 0.0, 1.22]", "[-1.22, 1.2209, 0.0, 1.22]"),
       "line_sets[0].offsets[3]: offset 1.22 is "},
      {"negative sigma", edit("\"offset_sigma\": 0.002", "\"offset_sigma\": -0.002"),
       "line_sets[0].offset_sigma: must be >= 0"},
      {"direction as string", edit("\"direction_deg\": 90.0", "\"direction_deg\": \"90\""),
       "line_sets[1].direction_deg: expected a number"},
      // Frames.
      {"no frames", edit("\"frames\": [", "\"frames\": [], \"x-old\": ["),
       "frames: expected an array of at least 1"},
      {"duplicate frame ids", edit("\"id\": \"f1\"", "\"id\": \"f0\""),
       "frames[1].id: frame id \"f0\" is also frames[0]"},
      {"numeric frame id", edit("\"id\": \"f0\"", "\"id\": 0"),
       "frames[0].id: expected a string, got integer 0"},
      {"empty frame id", edit("\"id\": \"f0\"", "\"id\": \"\""), "frames[0].id: must not be empty"},
      {"time decreasing", edit("\"time\": 0.1", "\"time\": -0.1"),
       "frames[1].time: time -0.1 is before frames[0].time 0.0"},
      {"missing lines",
       edit("\"lines\": [\n       {\"set\": \"lanes\", \"index\": 0, \"points\": [[102.5",
            "\"x-lines\": [\n       {\"set\": \"lanes\", \"index\": 0, \"points\": [[102.5"),
       "frames[1].lines: missing required key"},
      {"unknown set", edit("\"set\": \"lanes\", \"index\": 1", "\"set\": \"lane\", \"index\": 1"),
       "frames[0].lines[1].set: unknown line set \"lane\""},
      {"index out of range", edit("\"index\": 2", "\"index\": 3"),
       "frames[0].lines[2].index: index 3 is out of range"},
      {"negative index", edit("\"index\": 2", "\"index\": -1"), "frames[0].lines[2].index"},
      {"fractional index", edit("\"index\": 2", "\"index\": 2.0"),
       "frames[0].lines[2].index: expected an integer (written without fraction or exponent)"},
      {"duplicate line", edit("\"index\": 2", "\"index\": 0"),
       "frames[0].lines[2]: line 0 of set \"lanes\" is observed twice in this frame (also "
       "lines[0])"},
      {"empty points", edit("[[320.1, 479.0], [321.0, 300.2]]", "[]"),
       "frames[0].lines[1].points: expected an array of at least 1 element, got 0"},
      {"point with three numbers", edit("[180.0, 400.0]", "[180.0, 400.0, 1.0]"),
       "frames[0].lines[0].points[1]: expected an array of exactly 2 elements, got 3"},
      {"point as object", edit("[180.0, 400.0]", "{\"i\": 180.0, \"j\": 400.0}"),
       "frames[0].lines[0].points[1]: expected an array, got an object"},
      {"one point, no vanishing point",
       edit("[[321.1, 478.0], [322.0, 301.2]]", "[[321.1, 478.0]]"),
       "frames[1].lines[1].points: a line needs at least 2 points"},
      {"pixel 1e300", edit("[560.0, 475.0]", "[1e300, 475.0]"),
       "frames[0].lines[2].points[0]: pixel [1e+300, 475.0] is too far outside the 640x480 image"},
      {"pixel below the image", edit("[470.5, 390.0]", "[470.5, 960.5]"),
       "frames[0].lines[2].points[1]: pixel"},
      {"pixel left of the image", edit("[102.5, 471.0]", "[-640.5, 471.0]"),
       "frames[1].lines[0].points[0]"},
      {"unknown line key", edit("\"index\": 1,", "\"index\": 1, \"score\": 1,"),
       "frames[0].lines[1].score: unknown key"},
      {"quoted unknown key", edit("\"lateral\": 0.3,", "\"lateral\": 0.3, \"my key\": 1,"),
       "frames[0][\"my key\"]: unknown key"},
      {"vanishing point of unknown set",
       edit("{\"set\": \"lanes\", \"point\"", "{\"set\": \"kerbs\", \"point\""),
       "frames[0].vanishing_points[0].set: unknown line set \"kerbs\""},
      {"two vanishing points of one set",
       edit("[322.0, 160.0]}]", "[322.0, 160.0]}, {\"set\": \"lanes\", \"point\": [1.0, 2.0]}]"),
       "frames[0].vanishing_points[1]: line set \"lanes\" already has a vanishing point"},
      {"vanishing point too far", edit("[322.0, 160.0]", "[322.0, 2e6]"),
       "frames[0].vanishing_points[0].point: vanishing point [322.0, 2000000.0] is too far "
       "outside"},
      {"lateral as string", edit("\"lateral\": 0.3,", "\"lateral\": \"0.3\","),
       "frames[0].lateral: expected a number"},
      {"ground point pixel outside", edit("[150.0, 300.0]", "[150.0, 3000.0]"),
       "frames[0].ground_points[0].pixel"},
      {"ground point without ground", edit("\"ground\": [5.0, 1.22]", "\"x-ground\": [5.0, 1.22]"),
       "frames[0].ground_points[0].ground: missing required key"},
      {"truth without roll", edit("\"roll\": 0.5, ", ""),
       "frames[0].truth.roll: missing required key"},
      {"truth height zero", edit("\"height\": 0.6", "\"height\": 0.0"),
       "frames[0].truth.height: must be > 0"},
      {"truth unknown key", edit("\"lateral\": 0.3}", "\"lateral\": 0.3, \"z\": 1.0}"),
       "frames[0].truth.z: unknown key"},
      // Checkerboard.
      {"wrong corner count", edit("[100.0, 220.0], [120.0, 220.0]]", "[100.0, 220.0]]"),
       "checkerboard.views[0].corners: expected 4 corners (pattern 2 x 2), got 3"},
      {"pattern too small", edit("\"pattern\": [2, 2]", "\"pattern\": [1, 4]"),
       "checkerboard.pattern[0]: the pattern"},
      {"pattern fractional", edit("\"pattern\": [2, 2]", "\"pattern\": [2, 2.5]"),
       "checkerboard.pattern[1]: expected an integer"},
      {"pattern of three", edit("\"pattern\": [2, 2]", "\"pattern\": [2, 2, 1]"),
       "checkerboard.pattern: expected an array of exactly 2"},
      {"square zero", edit("\"square\": 0.025", "\"square\": 0"),
       "checkerboard.square: must be > 0"},
      {"reference view out of range", edit("\"reference_view\": 0", "\"reference_view\": 1"),
       "checkerboard.reference_view: view 1 does not exist"},
      {"no views", edit("\"views\": [{\"corners\"", "\"views\": [], \"x-v\": [{\"corners\""),
       "checkerboard.views: expected an array of at least 1"},
      {"corner outside", edit("[120.0, 200.0]", "[120.0, 1e300]"),
       "checkerboard.views[0].corners[1]: pixel"},
      {"origin with one number", edit("[2.0, 0.5]", "[2.0]"),
       "checkerboard.board_origin_on_ground: expected an array of exactly 2"},
  };
}

TEST(DatasetIo, MalformedDatasetsAreRefusedWithTheirPath) {
  const std::vector<Malformed> cases = MalformedCases();
  EXPECT_GE(cases.size(), 30u);
  for (const Malformed& c : cases) {
    try {
      ReadText(c.text);
      ADD_FAILURE() << c.name << ": expected InputError containing \"" << c.expected << "\"";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind("test.json: ", 0), 0u) << c.name << ": " << message;
      EXPECT_NE(message.find(c.expected), std::string::npos)
          << c.name << ": expected \"" << c.expected << "\" in\n  " << message;
    } catch (const std::exception& e) {
      ADD_FAILURE() << c.name << ": not an InputError: " << e.what();
    }
  }
}

// ---- frame by frame (ReadDatasetFileFrames: solve's and track's reader) ---------------------

std::string WriteTempFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/dataset_io_test_" + name + ".json";
  std::ofstream out(path, std::ios::binary);
  out << text;
  return path;
}

// The message of reading `path` whole, "" when it reads.
std::string WholeError(const std::string& path) {
  try {
    ReadDatasetFile(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The dataset read frame by frame (the header as `start` had it, the frames in order), and the
// message when it fails ("" when not); `each` may not see frames before `start`.
struct Streamed {
  Dataset dataset;
  std::string error;
  bool started = false;
};

Streamed ReadStreamed(const std::string& path) {
  Streamed r;
  try {
    const Dataset header = ReadDatasetFileFrames(
        path,
        [&](const Dataset& h) {
          EXPECT_FALSE(r.started) << "start called twice";
          EXPECT_TRUE(h.frames.empty());
          r.started = true;
          r.dataset = h;
        },
        [&](const Frame& frame) {
          EXPECT_TRUE(r.started) << "a frame before the header";
          r.dataset.frames.push_back(frame);
        });
    r.dataset.checkerboard = header.checkerboard;
  } catch (const InputError& e) {
    r.error = e.what();
  }
  return r;
}

TEST(DatasetIo, FramesOneByOneAreTheFileReadWhole) {
  for (const std::string name : {"paper_track", "floor_grid", "undulating_road"}) {
    const std::string path = testing::SourcePath("datasets/examples/" + name + ".json");
    const Dataset whole = ReadDatasetFile(path);
    const Streamed streamed = ReadStreamed(path);
    EXPECT_EQ(streamed.error, "") << name;
    EXPECT_EQ(WriteText(streamed.dataset), WriteText(whole)) << name;
  }
  // The checkerboard before the frames, and the frames before the camera (then read whole).
  const Dataset example = ReadText(CompleteExample());
  const std::string text = WriteText(example);
  const std::size_t frames = text.find("  \"frames\": "), board = text.find("  \"checkerboard\": ");
  ASSERT_LT(frames, board);
  const std::string board_first = text.substr(0, frames) +
                                  text.substr(board, text.size() - board - 2) + ",\n" +
                                  text.substr(frames, board - frames - 2) + "\n}\n";
  const std::size_t camera = text.find("  \"camera\": ");
  const std::string frames_first = text.substr(0, camera) + text.substr(frames, board - frames) +
                                   text.substr(camera, frames - camera) + text.substr(board);
  for (const std::string& variant : {board_first, frames_first}) {
    const std::string path = WriteTempFile("reordered", variant);
    ASSERT_EQ(WholeError(path), "") << variant;
    const Streamed streamed = ReadStreamed(path);
    EXPECT_EQ(streamed.error, "");
    EXPECT_EQ(WriteText(streamed.dataset), text);
  }
}

// A camera_position after the frames would have changed the camera's X they were read with: the
// frame-by-frame reader refuses it, naming it (the whole reader takes it).
TEST(DatasetIo, FramesOneByOneRefuseACameraPositionAfterTheFrames) {
  std::string text = WriteText(ReadText(kBase));
  const std::size_t position = text.find("  \"camera_position\": ");
  ASSERT_NE(position, std::string::npos);
  ASSERT_NE(ReadText(kBase).camera_x, 0.0);  // a camera_position that the frames need
  const std::size_t line_end = text.find('\n', position) + 1;
  const std::string member = text.substr(position, line_end - position);  // "...},\n"
  text.erase(position, line_end - position);
  ASSERT_NE(text.find("  \"frames\": "), std::string::npos);
  const std::string moved =
      text.substr(0, text.size() - 2) + ",\n" + member.substr(0, member.size() - 2) + "\n}\n";
  const std::string path = WriteTempFile("position_after", moved);
  ASSERT_EQ(WholeError(path), "") << moved;
  EXPECT_EQ(ReadDatasetFile(path).camera_x, ReadText(kBase).camera_x);
  const Streamed streamed = ReadStreamed(path);
  EXPECT_NE(streamed.error.find("camera_position: comes after `frames`"), std::string::npos)
      << streamed.error;
}

// Every malformed file gives the message that reading it whole gives, and no frame at or after
// the first one that breaks a rule reaches `each`.
TEST(DatasetIo, FramesOneByOneRefuseWhatTheWholeReaderRefuses) {
  std::vector<Malformed> cases = MalformedCases();
  // Repeats that the fixed-size id filter must catch, far apart and next to each other, and a
  // repeat after a frame that breaks another rule (that one reported, as the whole reader does).
  std::string many =
      "{\"format\": \"groundcal-dataset\", \"version\": 1, \"camera\": {\"width\": "
      "640, \"height\": 480, \"fx\": 500, \"fy\": 500, \"cx\": 320, \"cy\": 240}, "
      "\"line_sets\": [{\"name\": \"a\", \"offsets\": [0, 1]}], \"frames\": [";
  const auto frame = [](const std::string& id, double time) {
    return "{\"id\": \"" + id + "\", \"time\": " + std::to_string(time) +
           ", \"lines\": [{\"set\": \"a\", \"index\": 0, \"points\": [[1, 2], [3, 4]]}]}";
  };
  std::string far_repeat = many, near_repeat = many, time_then_repeat = many;
  for (int k = 0; k < 3000; ++k) {
    const std::string sep = k == 0 ? "" : ", ";
    far_repeat += sep + frame(k == 2500 ? "f17" : "f" + std::to_string(k), k);
    near_repeat += sep + frame(k == 7 ? "f6" : "f" + std::to_string(k), k);
    time_then_repeat += sep + frame(k == 2000 ? "f1" : "f" + std::to_string(k), k == 1000 ? -1 : k);
  }
  cases.push_back({"repeat far apart", far_repeat + "]}",
                   "frames[2500].id: frame id \"f17\" is also frames[17]"});
  cases.push_back(
      {"repeat next", near_repeat + "]}", "frames[7].id: frame id \"f6\" is also frames[6]"});
  cases.push_back({"time before a repeat", time_then_repeat + "]}", "frames[1000].time"});
  for (const Malformed& c : cases) {
    const std::string path = WriteTempFile("malformed", c.text);
    const std::string whole = WholeError(path);
    std::string expected = c.expected;  // named by the file here, not "test.json"
    if (expected.rfind("test.json: ", 0) == 0) expected = path + expected.substr(9);
    EXPECT_NE(whole.find(expected), std::string::npos) << c.name << ": " << whole;
    const Streamed streamed = ReadStreamed(path);
    EXPECT_EQ(streamed.error, whole) << c.name;
    // The frames given are those before the first one refused (a repeated id is confirmed once
    // the file is read: the frames after it were given).
    const std::size_t at = whole.find(": frames[");
    if (at != std::string::npos && whole.find("invalid JSON") == std::string::npos &&
        whole.find("ids must be unique") == std::string::npos) {
      const std::size_t bad = std::stoul(whole.substr(at + 9));
      EXPECT_LE(streamed.dataset.frames.size(), bad) << c.name;
    }
  }
}

TEST(DatasetIo, ParseErrorsGiveLineAndColumn) {
  try {
    ReadText("{\n  \"format\": \"groundcal-dataset\",\n  \"version\": tru\n}");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("test.json: version: invalid JSON at line 3, column 17"),
              std::string::npos)
        << e.what();
  }
}

// ---- the JSON helper on its own ------------------------------------------------------------

TEST(JsonReader, PathsAndMessages) {
  EXPECT_EQ(internal::JsonPathKey("", "frames"), "frames");
  EXPECT_EQ(internal::JsonPathIndex(internal::JsonPathKey("", "frames"), 3), "frames[3]");
  EXPECT_EQ(internal::JsonPathKey("frames[3]", "x-note"), "frames[3].x-note");
  EXPECT_EQ(internal::JsonPathKey("frames[3]", "a b"), "frames[3][\"a b\"]");
  EXPECT_EQ(internal::JsonPathKey("", "1st"), "[\"1st\"]");
  EXPECT_EQ(internal::JsonErrorMessage("f.json", "", "bad"), "f.json: (root): bad");
  EXPECT_EQ(internal::FormatNumber(NAN), "nan");
  EXPECT_EQ(internal::FormatNumber(0.1), "0.1");
}

TEST(JsonReader, CursorsAndObjects) {
  const internal::Json doc = internal::ParseJson(
      R"({"seed": 18446744073709551615, "n": -3, "list": [1, 2.5], "name": "s",
          "flag": true, "x-mine": 1, "obj": {"a": 1}})",
      "scenario.json");
  internal::ObjectReader root(internal::JsonCursor(doc, "scenario.json"));
  EXPECT_EQ(root.Required("seed").AsUInt64(), 18446744073709551615ull);
  EXPECT_EQ(root.Required("n").AsInt(), -3);
  EXPECT_THROW(root.Required("n").AsUInt64(), InputError);
  EXPECT_THROW(root.Required("seed").AsInt64(), InputError);
  EXPECT_EQ(root.Required("list").AsNumbers(2, 2), (std::vector<double>{1.0, 2.5}));
  EXPECT_EQ(root.Required("list").Element(1).path(), "list[1]");
  EXPECT_EQ(root.Required("name").AsString(), "s");
  EXPECT_EQ(root.OptionalBool("flag"), true);
  EXPECT_EQ(root.NumberOr("speed", 7.5), 7.5);
  EXPECT_FALSE(root.OptionalInt("missing").has_value());
  try {
    root.Finish();  // "obj" was not read
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scenario.json: obj: unknown key"), std::string::npos)
        << e.what();
  }
  internal::ObjectReader obj(root.Required("obj"));
  try {
    obj.Required("b");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "scenario.json: obj.b: missing required key");
  }
  EXPECT_EQ(obj.Required("a").AsIntInRange(0, 1), 1);
  EXPECT_THROW(obj.Required("a").AsIntInRange(2, 3), InputError);
  obj.Finish();
  root.Finish();  // everything read now; "x-mine" is the user's
}

}  // namespace
}  // namespace groundcal
