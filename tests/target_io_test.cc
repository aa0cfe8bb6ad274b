// Tests of the target file (dataset-format.md, "Target"): the reader and writer
// (src/io/target_io.cc), Target::Check and the chessboard's line sets (src/core/target_check.cc).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/error.h"
#include "groundcal/target.h"
#include "test_util.h"

namespace groundcal {
namespace {

using testing::SourcePath;

// The example of dataset-format.md's "Target" section, as written there.
const char kDocumentedExample[] = R"({
  "format": "groundcal-target",
  "version": 1,
  "line_sets": [
    {"name": "lanes", "direction_deg": 0.0, "offsets": [-5.25, -1.75, 1.75, 5.25],
     "offset_sigma": 0.01, "marking_width": 0.15, "marking": "bright"}
  ],
  "camera_position": {"x": 0.0},
  "mount_guess": {"yaw": 0.0, "pitch": -5.0, "roll": 0.0, "height": 1.3, "lateral": 0.0},
  "roi": {"near": 3.0, "far": 40.0}
}
)";

Target Parse(const std::string& text) {
  std::istringstream in(text);
  return ReadTarget(in, "t.json");
}

std::string Write(const Target& target) {
  std::ostringstream out;
  WriteTarget(target, out);
  return out.str();
}

// The message of the InputError that parsing `text` throws ("" and a failure when none).
std::string ErrorOf(const std::string& text) {
  try {
    Parse(text);
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void ExpectSameTarget(const Target& a, const Target& b) {
  ASSERT_EQ(a.line_sets.size(), b.line_sets.size());
  for (std::size_t k = 0; k < a.line_sets.size(); ++k) {
    const TargetLineSet& x = a.line_sets[k];
    const TargetLineSet& y = b.line_sets[k];
    EXPECT_EQ(x.set.name, y.set.name);
    EXPECT_EQ(x.set.direction_deg, y.set.direction_deg);
    EXPECT_EQ(x.set.offsets, y.set.offsets);
    EXPECT_EQ(x.set.offset_sigma, y.set.offset_sigma);
    EXPECT_EQ(x.marking_width, y.marking_width);
    EXPECT_EQ(x.marking, y.marking);
    EXPECT_EQ(x.dashed, y.dashed);
    ASSERT_EQ(x.lines.size(), y.lines.size());
    for (std::size_t j = 0; j < x.lines.size(); ++j) {
      EXPECT_EQ(x.lines[j].marking, y.lines[j].marking) << k << " " << j;
      EXPECT_EQ(x.lines[j].marking_width, y.lines[j].marking_width) << k << " " << j;
      EXPECT_EQ(x.lines[j].dashed, y.lines[j].dashed) << k << " " << j;
    }
  }
  EXPECT_EQ(a.camera_x, b.camera_x);
  EXPECT_EQ(std::signbit(a.camera_x), std::signbit(b.camera_x));
  ASSERT_EQ(a.mount_guess.has_value(), b.mount_guess.has_value());
  if (a.mount_guess) {
    EXPECT_EQ(a.mount_guess->yaw, b.mount_guess->yaw);
    EXPECT_EQ(a.mount_guess->pitch, b.mount_guess->pitch);
    EXPECT_EQ(a.mount_guess->roll, b.mount_guess->roll);
    EXPECT_EQ(a.mount_guess->height, b.mount_guess->height);
    EXPECT_EQ(a.mount_guess->lateral, b.mount_guess->lateral);
    EXPECT_EQ(a.mount_guess->x, b.mount_guess->x);
  }
  ASSERT_EQ(a.roi.has_value(), b.roi.has_value());
  if (a.roi) {
    EXPECT_EQ(a.roi->near, b.roi->near);
    EXPECT_EQ(a.roi->far, b.roi->far);
  }
  ASSERT_EQ(a.chessboard.has_value(), b.chessboard.has_value());
  if (a.chessboard) {
    EXPECT_EQ(a.chessboard->columns, b.chessboard->columns);
    EXPECT_EQ(a.chessboard->rows, b.chessboard->rows);
    EXPECT_EQ(a.chessboard->square, b.chessboard->square);
  }
}

TEST(TargetIo, DocumentedExampleParses) {
  const Target target = Parse(kDocumentedExample);
  ASSERT_EQ(target.line_sets.size(), 1u);
  const TargetLineSet& lanes = target.line_sets[0];
  EXPECT_EQ(lanes.set.name, "lanes");
  EXPECT_EQ(lanes.set.offsets, (std::vector<double>{-5.25, -1.75, 1.75, 5.25}));
  EXPECT_EQ(lanes.set.offset_sigma, 0.01);
  EXPECT_EQ(lanes.marking_width, 0.15);
  EXPECT_EQ(lanes.marking, Marking::kBright);
  EXPECT_FALSE(lanes.dashed);
  EXPECT_TRUE(lanes.lines.empty());
  ASSERT_TRUE(target.mount_guess);
  EXPECT_EQ(target.mount_guess->pitch, -5.0);
  EXPECT_EQ(target.mount_guess->height, 1.3);
  ASSERT_TRUE(target.roi);
  EXPECT_EQ(target.roi->near, 3.0);
  EXPECT_EQ(target.roi->far, 40.0);
  EXPECT_FALSE(target.chessboard);
  // Every line is the set's: bright paint 15 cm wide, solid.
  for (std::size_t k = 0; k < 4; ++k) {
    const ResolvedLine line = lanes.Line(k);
    EXPECT_EQ(line.marking, Marking::kBright);
    EXPECT_EQ(line.marking_width, 0.15);
    EXPECT_FALSE(line.dashed);
  }
}

// The example as the design page holds it (where the page is beside the repository), so that the
// copy above cannot drift from it; and the copy kept as a fuzz seed.
TEST(TargetIo, DesignPageExampleIsTheOneTested) {
  EXPECT_EQ(ReadText(SourcePath("tests/data/fuzz/target/seed-documented-example.json")),
            kDocumentedExample);
  const std::string page = SourcePath("../shared/design/dataset-format.md");
  if (!std::filesystem::exists(page)) GTEST_SKIP() << page << " is not here";
  const std::string text = ReadText(page);
  const std::size_t section = text.find("## Target");
  ASSERT_NE(section, std::string::npos);
  const std::size_t begin = text.find("```json\n", section);
  ASSERT_NE(begin, std::string::npos);
  const std::size_t end = text.find("```", begin + 8);
  EXPECT_EQ(text.substr(begin + 8, end - begin - 8), kDocumentedExample);
}

TEST(TargetIo, LinesOverrideTheirSet) {
  const Target target = ReadTargetFile(SourcePath("tests/data/fuzz/target/seed-mixed-lines.json"));
  ASSERT_EQ(target.line_sets.size(), 2u);
  const TargetLineSet& lanes = target.line_sets[0];
  ASSERT_EQ(lanes.lines.size(), 4u);
  // lines: [{"marking": "edge"}, {"dashed": true}, {"dashed": true, "marking_width": 0.12}, {}]
  EXPECT_EQ(lanes.Line(0).marking, Marking::kEdge);
  EXPECT_EQ(lanes.Line(0).marking_width, 0.0);  // an edge has no width
  EXPECT_EQ(lanes.Line(1).marking, Marking::kBright);
  EXPECT_TRUE(lanes.Line(1).dashed);
  EXPECT_EQ(lanes.Line(1).marking_width, 0.15);
  EXPECT_EQ(lanes.Line(2).marking_width, 0.12);
  EXPECT_TRUE(lanes.Line(2).dashed);
  EXPECT_FALSE(lanes.Line(3).dashed);
  EXPECT_EQ(lanes.Line(3).marking_width, 0.15);
  const TargetLineSet& joints = target.line_sets[1];
  EXPECT_EQ(joints.marking, Marking::kDark);
  EXPECT_EQ(joints.set.direction_deg, 90.0);
  EXPECT_EQ(joints.marking_width, 0.0);  // default: thin lines
  EXPECT_EQ(joints.Line(2).marking, Marking::kDark);
  EXPECT_EQ(target.camera_x, 0.5);
}

TEST(TargetIo, RoundTripIsBitForBit) {
  Target target;
  TargetLineSet set;
  set.set.name = "lanes";
  set.set.direction_deg = 0.1;
  set.set.offsets = {-1.0 / 3.0, 1.7500000000000002, 5.25};
  set.set.offset_sigma = 1e-300;
  set.marking_width = 0.15;
  set.marking = Marking::kDark;
  set.dashed = true;
  set.lines.resize(3);
  set.lines[0].marking = Marking::kEdge;
  set.lines[1].marking_width = 0.1 + 0.2;
  set.lines[1].dashed = false;
  set.lines[2].marking = Marking::kBright;
  target.line_sets.push_back(set);
  target.camera_x = -0.0;
  GroundPose guess;
  guess.yaw = 1e-17;
  guess.pitch = -5.123456789012345;
  guess.roll = 0.3;
  guess.height = 1.3;
  guess.lateral = -0.25;
  guess.x = 0.7;
  target.mount_guess = guess;
  target.roi = GroundRoi{2.5, 1e6};
  const std::string text = Write(target);
  const Target read = Parse(text);
  ExpectSameTarget(read, target);
  EXPECT_EQ(Write(read), text);

  Target board;
  board.chessboard = TargetChessboard{9, 6, 0.025};
  const std::string board_text = Write(board);
  const Target board_read = Parse(board_text);
  ExpectSameTarget(board_read, board);
  EXPECT_EQ(Write(board_read), board_text);
  EXPECT_EQ(board_text.find("line_sets"), std::string::npos) << board_text;
}

TEST(TargetIo, FileRoundTripAndMissingFile) {
  const Target target = Parse(kDocumentedExample);
  const std::string path = ::testing::TempDir() + "/target_io_round_trip.json";
  WriteTargetFile(target, path);
  ExpectSameTarget(ReadTargetFile(path), target);
  EXPECT_EQ(ReadText(path), Write(target));
  std::filesystem::remove(path);
  try {
    ReadTargetFile("/nonexistent/target.json");
    ADD_FAILURE() << "a missing file was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/target.json"), std::string::npos)
        << e.what();
  }
}

// The corners of a 9 x 6 board (dataset-format.md: origin at the first inner corner, board x
// along X, board y along -Y): corner (c, r) lies at ground (c * square, -r * square), on row r
// and column c, whose offsets are read along the sets' normals.
TEST(TargetIo, ChessboardExpandsToRowsAndColumns) {
  const Target target = Parse(
      R"({"format": "groundcal-target", "version": 1,
          "chessboard": {"pattern": [9, 6], "square": 0.025}})");
  ASSERT_TRUE(target.chessboard);
  EXPECT_EQ(target.chessboard->columns, 9);
  EXPECT_EQ(target.chessboard->rows, 6);
  EXPECT_TRUE(target.line_sets.empty());
  const std::vector<LineSet> sets = target.DatasetLineSets();
  ASSERT_EQ(sets.size(), 2u);
  const LineSet& rows = sets[0];
  const LineSet& columns = sets[1];
  EXPECT_EQ(rows.name, "rows");
  EXPECT_EQ(rows.direction_deg, 0.0);
  EXPECT_EQ(columns.name, "columns");
  EXPECT_EQ(columns.direction_deg, 90.0);
  ASSERT_EQ(rows.offsets.size(), 6u);
  ASSERT_EQ(columns.offsets.size(), 9u);
  // "offsets -r·square" and "-c·square", the first one 0 (not -0).
  for (int r = 0; r < 6; ++r) EXPECT_EQ(rows.offsets[r], -r * 0.025) << r;
  for (int c = 0; c < 9; ++c) EXPECT_EQ(columns.offsets[c], -c * 0.025) << c;
  EXPECT_FALSE(std::signbit(rows.offsets[0]));
  EXPECT_FALSE(std::signbit(columns.offsets[0]));
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 9; ++c) {
      const Eigen::Vector3d corner(c * 0.025, -r * 0.025, 0.0);
      EXPECT_NEAR(corner.dot(rows.Normal()), rows.offsets[r], 1e-15) << c << " " << r;
      EXPECT_NEAR(corner.dot(columns.Normal()), columns.offsets[c], 1e-15) << c << " " << r;
      // The rows run along X, the columns along Y.
      EXPECT_NEAR(rows.Direction().x(), 1.0, 1e-15);
      EXPECT_NEAR(std::abs(columns.Direction().y()), 1.0, 1e-15);
    }
  }
  for (const LineSet& set : sets) EXPECT_NO_THROW(set.Check());
  // A target with line sets gives those.
  const Target road = Parse(kDocumentedExample);
  ASSERT_EQ(road.DatasetLineSets().size(), 1u);
  EXPECT_EQ(road.DatasetLineSets()[0].offsets, road.line_sets[0].set.offsets);
}

TEST(TargetIo, MarkingNames) {
  EXPECT_STREQ(MarkingName(Marking::kBright), "bright");
  EXPECT_STREQ(MarkingName(Marking::kDark), "dark");
  EXPECT_STREQ(MarkingName(Marking::kEdge), "edge");
  EXPECT_EQ(ParseMarking("edge"), Marking::kEdge);
  EXPECT_THROW(ParseMarking("white"), InputError);
}

// Each file of tests/data/bad-targets/ is refused with the message of expected.tsv
// ("<file>\t<message after the source>"), exactly.
TEST(TargetIo, BadFilesAreRefusedWithTheirPathAndMessage) {
  const std::string folder = SourcePath("tests/data/bad-targets");
  std::ifstream table(folder + "/expected.tsv");
  ASSERT_TRUE(table) << folder << "/expected.tsv";
  std::map<std::string, std::string> expected;
  std::string row;
  while (std::getline(table, row)) {
    if (row.empty() || row[0] == '#') continue;
    const std::size_t tab = row.find('\t');
    ASSERT_NE(tab, std::string::npos) << row;
    expected[row.substr(0, tab)] = row.substr(tab + 1);
  }
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".json") continue;
    ++files;
    const auto it = expected.find(name);
    if (it == expected.end()) {
      ADD_FAILURE() << name << " has no row in expected.tsv";
      continue;
    }
    const std::string path = entry.path().string();
    try {
      ReadTargetFile(path);
      ADD_FAILURE() << name << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), path + ": " + it->second) << name;
    }
  }
  EXPECT_EQ(files, expected.size()) << "rows of expected.tsv without a file";
  EXPECT_GE(files, 30u);
}

// Target::Check holds the rules for targets built in memory too, with the same paths.
TEST(TargetIo, CheckRefusesTargetsBuiltInMemory) {
  Target target = Parse(kDocumentedExample);
  EXPECT_NO_THROW(target.Check());
  Target edge_set = target;
  edge_set.line_sets[0].marking = Marking::kEdge;
  try {
    edge_set.Check("mem");
    ADD_FAILURE() << "an edge set was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("mem: line_sets[0].marking: ", 0), 0u) << e.what();
  }
  Target far = target;
  far.roi->far = std::nan("");
  EXPECT_THROW(far.Check(), InputError);
  Target both = target;
  both.chessboard = TargetChessboard{9, 6, 0.025};
  EXPECT_THROW(both.Check(), InputError);
  Target none = target;
  none.line_sets.clear();
  EXPECT_THROW(none.Check(), InputError);
  Target guess = target;
  guess.mount_guess->height = -1.3;
  EXPECT_THROW(guess.Check(), InputError);
}

TEST(TargetIo, ExtensionKeysAreAllowedEverywhere) {
  std::string text = kDocumentedExample;
  text.replace(text.find("\"version\": 1,"), 13, "\"version\": 1, \"x-site\": \"garage\",");
  text.replace(text.find("\"marking\": \"bright\"}"), 20,
               "\"marking\": \"bright\", \"x-paint\": {\"brand\": 1}}");
  text.replace(text.find("\"far\": 40.0}"), 12, "\"far\": 40.0, \"x-why\": null}");
  EXPECT_NO_THROW(Parse(text));
}

TEST(TargetIo, NotATargetFile) {
  EXPECT_EQ(ErrorOf("").rfind("t.json: (root): invalid JSON at line 1, column 1: ", 0), 0u);
  EXPECT_EQ(ErrorOf("[]"), "t.json: (root): expected an object, got an array of 0 elements");
}

}  // namespace
}  // namespace groundcal
