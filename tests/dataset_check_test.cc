// Input checks for library users: a Dataset (or Result) built in memory breaks the same rules of
// dataset-format.md as a file, and the entry points (SolveDataset, Refine, the OpenCV baselines)
// refuse it with the reader's message instead of indexing past an array or answering wrongly.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "../src/core/check_util.h"
#include "../src/io/json_reader.h"
#include "groundcal/baselines.h"
#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "groundcal/simulator.h"
#include "test_util.h"

namespace groundcal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The one-frame dataset of the shell tests: three lanes, four points each, no distortion.
Dataset Minimal() { return ReadDatasetFile(testing::SourcePath("tests/data/good/minimal.json")); }

// The example drive with ground points and a checkerboard session (for the baselines).
Dataset PaperTrack() {
  Dataset d = ReadDatasetFile(testing::SourcePath("datasets/examples/paper_track.json"));
  d.frames.resize(3);
  return d;
}

struct BadCase {
  const char* name;
  std::function<void(Dataset*)> edit;
  const char* expected;  // the start of the message after "mem: "
};

// Datasets that break one rule each, as a library user could build them.
std::vector<BadCase> BadCases() {
  return {
      {"line index out of range", [](Dataset* d) { d->frames[0].lines[1].index = 5; },
       "frames[0].lines[1].index: index 5 is out of range: line set \"lanes\" has 3 offsets"},
      {"negative line index", [](Dataset* d) { d->frames[0].lines[1].index = -1; },
       "frames[0].lines[1].index: index -1 is out of range"},
      {"unknown set name", [](Dataset* d) { d->frames[0].lines[2].set = "kerbs"; },
       "frames[0].lines[2].set: unknown line set \"kerbs\""},
      {"NaN pixel", [](Dataset* d) { d->frames[0].lines[0].points[2].x() = kNaN; },
       "frames[0].lines[0].points[2]: pixel [nan, "},
      {"infinite pixel",
       [](Dataset* d) {
         d->frames[0].lines[2].points[0].y() = std::numeric_limits<double>::infinity();
       },
       "frames[0].lines[2].points[0]: pixel"},
      {"zero points", [](Dataset* d) { d->frames[0].lines[2].points.clear(); },
       "frames[0].lines[2].points: expected an array of at least 1 element, got 0"},
      {"one point and no vanishing point",
       [](Dataset* d) { d->frames[0].lines[2].points.resize(1); },
       "frames[0].lines[2].points: a line needs at least 2 points"},
      {"line observed twice", [](Dataset* d) { d->frames[0].lines[2].index = 0; },
       "frames[0].lines[2]: line 0 of set \"lanes\" is observed twice"},
      {"no frames", [](Dataset* d) { d->frames.clear(); },
       "frames: expected an array of at least 1 element, got 0"},
      {"no line sets",
       [](Dataset* d) {
         d->line_sets.clear();
         d->frames[0].lines.clear();
       },
       "line_sets: expected an array of at least 1 element, got 0"},
      {"duplicate frame id",
       [](Dataset* d) { d->frames.insert(d->frames.begin() + 1, d->frames[0]); },
       "frames[1].id: frame id \"000000\" is also frames[0]"},
      {"empty frame id", [](Dataset* d) { d->frames[0].id.clear(); },
       "frames[0].id: must not be empty"},
      {"NaN offset", [](Dataset* d) { d->line_sets[0].offsets[1] = kNaN; },
       "line_sets[0].offsets[1]: must be finite, got nan"},
      {"offsets 1e-12 m apart",
       [](Dataset* d) {
         d->line_sets[0].offsets = {0.0, 1e-12, 1.22};
       },
       "line_sets[0].offsets[1]: offset 1e-12 is 1e-12 m from offsets[0] (0.0)"},
      {"one offset", [](Dataset* d) { d->line_sets[0].offsets.resize(1); },
       "line_sets[0].offsets: expected an array of at least 2 elements, got 1"},
      {"NaN direction", [](Dataset* d) { d->line_sets[0].direction_deg = kNaN; },
       "line_sets[0].direction_deg: must be finite, got nan"},
      {"NaN camera_x", [](Dataset* d) { d->camera_x = kNaN; },
       "camera_position.x: must be finite, got nan"},
      {"focal length 1e-6 px", [](Dataset* d) { d->camera.fx = d->camera.fy = 1e-6; },
       "camera.fx: 1e-06 px is implausible"},
      {"zero width", [](Dataset* d) { d->camera.width = 0; },
       "camera.width: must be a positive integer, got 0"},
      {"three distortion coefficients",
       [](Dataset* d) {
         d->camera.distortion = {0.1, 0.0, 0.0};
       },
       "camera.distortion: expected 0, 4, 5, 8, 12 or 14 coefficients"},
      {"NaN lateral", [](Dataset* d) { d->frames[0].lateral = kNaN; },
       "frames[0].lateral: must be finite, got nan"},
      {"NaN time", [](Dataset* d) { d->frames[0].time = kNaN; },
       "frames[0].time: must be finite, got nan"},
      {"truth under the ground", [](Dataset* d) { d->frames[0].truth->height = -0.6; },
       "frames[0].truth.height: must be > 0, got -0.6"},
      {"vanishing point of an unknown set",
       [](Dataset* d) {
         d->frames[0].vanishing_points.push_back({"kerbs", {320.0, 100.0}});
       },
       "frames[0].vanishing_points[0].set: unknown line set \"kerbs\""},
  };
}

// The entry point's InputError, or a description of what happened instead.
std::string ErrorOf(const std::function<void()>& run) {
  try {
    run();
    return "(no error)";
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("(not an InputError: ") + e.what() + ")";
  }
}

void ExpectRefused(const std::string& entry, const BadCase& c, const std::string& message) {
  EXPECT_EQ(message.rfind(std::string("mem: ") + c.expected, 0), 0u)
      << entry << ", " << c.name << ": expected \"mem: " << c.expected << "...\", got\n  "
      << message;
}

TEST(EntryPointsCheck, SolveDatasetRefusesWhatTheReaderRefuses) {
  for (const BadCase& c : BadCases()) {
    Dataset d = Minimal();
    c.edit(&d);
    ExpectRefused("SolveDataset", c, ErrorOf([&] { SolveDataset(d, {}, "mem"); }));
  }
}

TEST(EntryPointsCheck, RefineRefusesWhatTheReaderRefuses) {
  RefineOptions options;
  options.max_iterations = 5;
  options.covariance = false;
  for (const BadCase& c : BadCases()) {
    Dataset d = Minimal();
    c.edit(&d);
    ExpectRefused("Refine", c, ErrorOf([&] { Refine(d, options, "mem"); }));
    ExpectRefused("Refine (mount)", c, ErrorOf([&] {
                    RefineOptions mount = options;
                    mount.model = RefineModel::kMount;
                    Refine(d, mount, "mem");
                  }));
    const std::vector<std::optional<GroundPose>> initial(d.frames.size());
    ExpectRefused("Refine (initial poses)", c,
                  ErrorOf([&] { Refine(d, initial, options, "mem"); }));
  }
}

TEST(EntryPointsCheck, BaselinesRefuseWhatTheReaderRefuses) {
  for (const BadCase& c : BadCases()) {
    if (std::string(c.name) == "truth under the ground") continue;  // paper_track has no truth
    Dataset d = PaperTrack();
    // The cases edit the minimal dataset's first frame: give paper_track's the same shape.
    d.frames[0].lines = Minimal().frames[0].lines;
    d.frames[0].id = "000000";
    d.frames[0].truth = Minimal().frames[0].truth;
    d.line_sets = Minimal().line_sets;
    for (Frame& f : d.frames) {
      for (LineObservation& line : f.lines) line.set = "lanes";
    }
    c.edit(&d);
    ExpectRefused("SolveOpenCvPnp", c, ErrorOf([&] { SolveOpenCvPnp(d, {}, "mem"); }));
    ExpectRefused("SolveOpenCvStatic", c, ErrorOf([&] { SolveOpenCvStatic(d, {}, "mem"); }));
  }
}

// The pixels of the ground points and corners are checked too (before: a per-frame error).
TEST(EntryPointsCheck, BaselinesRefuseNonFinitePixels) {
  Dataset d = PaperTrack();
  d.frames[1].ground_points[2].pixel.y() = kNaN;
  const std::string pnp = ErrorOf([&] { SolveOpenCvPnp(d, {}, "mem"); });
  EXPECT_EQ(pnp.rfind("mem: frames[1].ground_points[2].pixel: pixel [", 0), 0u) << pnp;
  d = PaperTrack();
  d.checkerboard->views[0][7].x() = kNaN;
  const std::string board = ErrorOf([&] { SolveOpenCvStatic(d, {}, "mem"); });
  EXPECT_EQ(board.rfind("mem: checkerboard.views[0].corners[7]: pixel [nan, ", 0), 0u) << board;
}

TEST(EntryPointsCheck, RefineRefusesBadInitialPoses) {
  Dataset d = Minimal();
  std::vector<std::optional<GroundPose>> initial(1);
  initial[0] = d.frames[0].truth;
  initial[0]->pitch = kNaN;
  const std::string message = ErrorOf([&] { Refine(d, initial, {}, "mem"); });
  EXPECT_EQ(message.rfind("initial poses[0].pitch: must be finite, got nan", 0), 0u) << message;
}

TEST(EntryPointsCheck, AValidDatasetIsSolvedAsBefore) {
  const Dataset d = Minimal();
  const Result result = SolveDataset(d, {}, "mem");
  ASSERT_EQ(result.summary.ok, 1) << result.frames[0].error;
  EXPECT_NEAR(result.frames[0].pose.pitch, -10.0, 0.05);
}

// ---- the checks themselves -------------------------------------------------------------------

std::string CheckError(const std::function<void()>& check) {
  try {
    check();
    return "(no error)";
  } catch (const InputError& e) {
    return e.what();
  }
}

TEST(DatasetCheck, NamesTheSourceAndThePath) {
  Dataset d = Minimal();
  d.Check();
  d.frames[0].lines[1].index = 5;
  EXPECT_EQ(CheckError([&] { d.Check(); }),
            "<dataset>: frames[0].lines[1].index: index 5 is out of range: line set \"lanes\" "
            "has 3 offsets (indices 0 to 2)");
  EXPECT_EQ(CheckError([&] { d.Check("d.json"); }).rfind("d.json: frames[0].lines[1].index: ", 0),
            0u);
  // The structs inside check their own fields under the path they are given.
  EXPECT_EQ(CheckError([&] { d.frames[0].Check(d); }).rfind("<dataset>: frame.lines[1].index: ", 0),
            0u);
  EXPECT_EQ(CheckError([&] {
              d.frames[0].Check(d, "s", "frames[7]");
            }).rfind("s: frames[7].lines[1].index: ", 0),
            0u);
  LineSet set = d.line_sets[0];
  set.name.clear();
  EXPECT_EQ(CheckError([&] { set.Check(); }), "<dataset>: line_set.name: must not be empty");
  CameraIntrinsics camera = d.camera;
  camera.cy = kNaN;
  EXPECT_EQ(CheckError([&] { camera.Check(); }), "<camera>: camera.cy: must be finite, got nan");
  Checkerboard board;
  board.columns = board.rows = 2;
  board.square = 0.03;
  board.views = {{{1, 1}, {2, 1}, {1, 2}, {2, 2}}};
  board.Check(d.camera);
  board.reference_view = 1;
  EXPECT_EQ(CheckError([&] { board.Check(d.camera); }),
            "<dataset>: checkerboard.reference_view: view 1 does not exist: there is 1 view (0 to "
            "0)");
}

// A user's long name goes into a message cut to kMaxQuotedBytes with its length, and the list of
// a dataset's line sets to ten names.
TEST(DatasetCheck, MessagesQuoteLongNamesCut) {
  Dataset d = Minimal();
  d.frames[0].lines[2].set = std::string(100000, 'k');
  const std::string long_name = CheckError([&] { d.Check(); });
  EXPECT_EQ(long_name, "<dataset>: frames[0].lines[2].set: unknown line set \"" +
                           std::string(internal::kMaxQuotedBytes, 'k') +
                           "\"... (100000 bytes) (the dataset's line sets: \"lanes\")");
  // Cut between UTF-8 characters: 30 two-byte characters fill 60 bytes, 31 do not fit.
  std::string accents;
  for (int k = 0; k < 31; ++k) accents += "\xc3\xa9";
  EXPECT_EQ(internal::Quoted(accents), "\"" + accents.substr(0, 60) + "\"... (62 bytes)");
  d = Minimal();
  for (int k = 0; k < 25; ++k) {
    LineSet set = d.line_sets[0];
    set.name = "set" + std::to_string(k);
    d.line_sets.push_back(set);
  }
  d.frames[0].lines[2].set = "kerbs";
  EXPECT_NE(CheckError([&] { d.Check(); })
                .find("(the dataset's line sets: \"lanes\", \"set0\", \"set1\", \"set2\", "
                      "\"set3\", \"set4\", \"set5\", \"set6\", \"set7\", \"set8\" and 16 more)"),
            std::string::npos);
}

// Errors come in the order of a file: the camera, the line sets, then each frame in turn.
TEST(DatasetCheck, ReportsTheFirstProblemInFileOrder) {
  Dataset d = Minimal();
  d.frames.push_back(d.frames[0]);
  d.frames[1].id = "000001";
  d.frames[1].lines[0].points[0].x() = kNaN;
  d.frames[0].lines[2].set = "kerbs";
  EXPECT_NE(CheckError([&] { d.Check(); }).find("frames[0].lines[2].set"), std::string::npos);
  d.line_sets[0].offsets[2] = d.line_sets[0].offsets[0];
  EXPECT_NE(CheckError([&] { d.Check(); }).find("line_sets[0].offsets[2]: offset -1.22 is also"),
            std::string::npos);
  d.camera.fx = -1.0;
  EXPECT_NE(CheckError([&] { d.Check(); }).find("camera.fx: must be > 0, got -1.0"),
            std::string::npos);
}

TEST(DatasetCheck, OffsetsMustBeAMillimetreApart) {
  LineSet set{"s", 0.0, {0.0, kMinOffsetSeparation, 2.0}, 0.0, {}};
  EXPECT_NO_THROW(set.Check());
  set.offsets = {0.0, 2.0, 0.0009999};
  EXPECT_EQ(
      CheckError([&] { set.Check(); }),
      "<dataset>: line_set.offsets[2]: offset 0.0009999 is 0.0009999 m from offsets[0] (0.0): "
      "offsets of one set must be at least 0.001 m apart (closer lines are one line seen "
      "twice)");
  // Of several close pairs, the one whose later offset comes first in the set.
  set.offsets = {5.0, 1.0, 3.0, 1.0005, 5.0002};
  EXPECT_NE(CheckError([&] { set.Check(); }).find("offsets[3]: offset 1.0005 is "),
            std::string::npos);
  set.offsets = {-0.0, 0.0};
  EXPECT_NE(CheckError([&] {
              set.Check();
            }).find("offsets[1]: offset 0.0 is also offsets[0]: the offsets must be distinct"),
            std::string::npos);
  // Linear-logarithmic: 10^6 offsets a metre apart are checked at once.
  set.offsets.clear();
  for (int k = 0; k < 1000000; ++k) set.offsets.push_back(1000000.0 - k);
  EXPECT_NO_THROW(set.Check());
  set.offsets.back() = 2.0005;
  EXPECT_NE(CheckError([&] { set.Check(); }).find("offsets[999999]: offset 2.0005 is"),
            std::string::npos);
}

// Every ground length within kMaxGroundDistance: camera_position.x of 1.797e308 once passed as
// finite and overflowed a frame's closed-form x to -inf in Refine's result (the fuzz regression
// tests/data/fuzz/solve/camera-position-x-dbl-max.json).
TEST(DatasetCheck, GroundLengthsWithinAThousandKilometres) {
  const Dataset good = Minimal();
  const std::string beyond = " m is beyond 1000000.0 m, the limit of every ground length";
  Dataset d = good;
  d.camera_x = DBL_MAX;
  EXPECT_EQ(CheckError([&] { d.Check(); }),
            "<dataset>: camera_position.x: a ground length of 1.7976931348623157e+308" + beyond +
                " (a unit error?)");
  d.camera_x = -kMaxGroundDistance;
  EXPECT_NO_THROW(d.Check());
  const std::vector<std::pair<std::function<void(Dataset*)>, std::string>> cases = {
      {[](Dataset* e) { e->line_sets[0].offsets[1] = 1e6 + 1.0; }, "line_sets[0].offsets[1]"},
      {[](Dataset* e) { e->frames[0].lateral = -2e6; }, "frames[0].lateral"},
      {[](Dataset* e) {
         e->frames[0].ground_points.push_back({{1.0, 1e300}, {10.0, 10.0}});
       },
       "frames[0].ground_points[0].ground[1]"},
      {[](Dataset* e) { e->frames[0].truth = GroundPose{0, -5, 0, 1e7, 0, std::nullopt}; },
       "frames[0].truth.height"},
      {[](Dataset* e) {
         e->frames[0].truth = GroundPose{0, -5, 0, 1.2, 0, std::nullopt};
         e->frames[0].truth->x = -DBL_MAX;
       },
       "frames[0].truth.x"},
  };
  for (const auto& [edit, path] : cases) {
    d = good;
    edit(&d);
    const std::string message = CheckError([&] { d.Check(); });
    EXPECT_EQ(message.rfind("<dataset>: " + path + ": a ground length of ", 0), 0u) << message;
    EXPECT_NE(message.find(beyond), std::string::npos) << message;
  }
}

// The closed form's own message, for views built by hand: both offsets, every digit.
TEST(DatasetCheck, SolverNamesBothEqualOffsets) {
  LineSetView view;
  view.name = "s";
  view.offsets = {1.0, 1.0 + 1e-12, 3.0};
  view.points = {{{100, 400}, {200, 300}}, {{110, 400}, {210, 300}}, {{500, 400}, {400, 300}}};
  try {
    SolveLineSet(testing::WorkedExampleK(), view, 0.0, std::nullopt);
    FAIL() << "no DegenerateError";
  } catch (const DegenerateError& e) {
    EXPECT_NE(std::string(e.what()).find("two lines have equal offsets (1.0 m and "
                                         "1.000000000001 m)"),
              std::string::npos)
        << e.what();
  }
}

CameraIntrinsics Camera640() {
  CameraIntrinsics c;
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 500.0;
  c.cx = 319.5;
  c.cy = 239.5;
  return c;
}

TEST(CameraCheck, FieldOfViewFromOneToOneHundredSeventyNineDegrees) {
  CameraIntrinsics c = Camera640();
  const double at_1_deg = 320.0 / std::tan(0.5 * M_PI / 180.0);     // 36 669.6 px
  const double at_179_deg = 320.0 / std::tan(89.5 * M_PI / 180.0);  // 2.79 px
  for (const double f : {at_1_deg * 0.999, at_179_deg * 1.001}) {
    c.fx = c.fy = f;
    EXPECT_NO_THROW(c.Check()) << f;
  }
  c.fx = c.fy = at_1_deg * 1.001;
  EXPECT_NE(CheckError([&] { c.Check(); }).find("camera.fx: "), std::string::npos);
  c.fx = c.fy = at_179_deg * 0.999;
  EXPECT_NE(CheckError([&] { c.Check(); }).find("field of view of 179"), std::string::npos);
  // The longer side counts, for both focal lengths: a portrait image.
  c = Camera640();
  std::swap(c.width, c.height);
  std::swap(c.cx, c.cy);
  c.fx = c.fy = at_1_deg * 0.999;
  EXPECT_NO_THROW(c.Check());
}

TEST(CameraCheck, AspectPrincipalPointSizeAndTilt) {
  CameraIntrinsics c = Camera640();
  c.fy = c.fx / 3.9;
  EXPECT_NO_THROW(c.Check());
  c.fy = c.fx / 4.1;
  EXPECT_NE(CheckError([&] { c.Check(); }).find("camera.fy: fx / fy = 4.1 is implausible"),
            std::string::npos);
  c = Camera640();
  c.cx = -640.0;
  c.cy = 960.0;
  EXPECT_NO_THROW(c.Check());
  c.cy = 960.5;
  EXPECT_NE(CheckError([&] { c.Check(); }).find("camera.cy: 960.5 puts the principal point"),
            std::string::npos);
  c = Camera640();
  c.width = kMaxImageSide;
  c.fx = c.fy = 50000.0;
  c.cx = 50000.0;
  EXPECT_NO_THROW(c.Check());
  c.width = kMaxImageSide + 1;
  EXPECT_NE(CheckError([&] { c.Check(); }).find("camera.width: 100001 pixels is implausible"),
            std::string::npos);
  c = Camera640();
  c.distortion.assign(14, 0.0);
  c.distortion[13] = 44.0 * M_PI / 180.0;
  EXPECT_NO_THROW(c.Check());
  c.distortion[13] = -46.0 * M_PI / 180.0;
  EXPECT_NE(CheckError([&] { c.Check(); }).find("camera.distortion[13]: tau_y = "),
            std::string::npos);
}

TEST(CameraCheck, DistortionMustBeOneToOneOverTheImage) {
  CameraIntrinsics c = Camera640();
  // Barrel distortion whose radius r (1 + k1 r^2) peaks at r = 1 / sqrt(-3 k1): with k1 = -0.4
  // at 0.913, distorted radius 0.609 (304 px), short of the corner (400 px): folds.
  c.distortion = {-0.4, 0.0, 0.0, 0.0};
  const std::string message = CheckError([&] { c.Check(); });
  EXPECT_EQ(message.rfind("<camera>: camera.distortion: the distortion folds back 304", 0), 0u)
      << message;
  EXPECT_NE(message.find("farthest corner is 400 px away"), std::string::npos) << message;
  // With k1 = -0.25 the peak (distorted radius 0.770, 385 px) is still short of it; -0.2 (0.861,
  // 430 px) reaches it.
  c.distortion = {-0.25, 0.0, 0.0, 0.0};
  EXPECT_THROW(c.Check(), InputError);
  c.distortion = {-0.2, 0.0, 0.0, 0.0};
  EXPECT_NO_THROW(c.Check());
  // A rational model r / (1 + 2 r^2), which peaks at r = 0.707 (distorted 0.354, 177 px).
  c.distortion = {0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0};
  EXPECT_NE(CheckError([&] { c.Check(); }).find("folds back 17"), std::string::npos);
  // Its denominator 1 - 2 r^2 crossing zero at r = 0.707 is beyond the corner (reached at
  // r = 0.45): one to one over the image.
  c.distortion = {0.0, 0.0, 0.0, 0.0, 0.0, -2.0, 0.0, 0.0};
  EXPECT_NO_THROW(c.Check());
  // Strong tangential distortion turns the image over (the Jacobian's determinant changes sign
  // 0.62 from the centre, towards 191 deg, with p1 = 0.5).
  c.distortion = {0.0, 0.0, 0.5, 0.0};
  EXPECT_NE(CheckError([&] { c.Check(); }).find("towards 191.2 deg"), std::string::npos);
  c.distortion = {0.0, 0.0, 0.01, 0.0};
  EXPECT_NO_THROW(c.Check());
  // A corner beyond 89.75 deg from the axis (a 179 deg lens, the principal point one image width
  // outside) is not reached.
  c = Camera640();
  c.fx = c.fy = 2.8;
  c.cx = -640.0;
  c.distortion = {1e-12, 0.0, 0.0, 0.0};
  EXPECT_NE(CheckError([&] { c.Check(); }).find("short of the image's farthest corner"),
            std::string::npos);
}

// The limits are for implausible numbers: every camera of the project's data passes.
TEST(CameraCheck, EveryKnownCameraPasses) {
  const CameraIntrinsics opencv_sample =
      ReadOpenCvIntrinsics("/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml");
  EXPECT_NO_THROW(opencv_sample.Check());
  // The Bouguet toolbox's example: its published intrinsics (640x480).
  CameraIntrinsics bouguet;
  bouguet.width = 640;
  bouguet.height = 480;
  bouguet.fx = 657.46290;
  bouguet.fy = 657.94673;
  bouguet.cx = 303.13665;
  bouguet.cy = 242.56935;
  bouguet.distortion = {-0.25403, 0.12143, -0.00021, 0.00002, 0.0};
  EXPECT_NO_THROW(bouguet.Check());
  for (const char* name : {"floor_grid", "paper_track", "undulating_road"}) {
    EXPECT_NO_THROW(ReadDatasetFile(testing::SourcePath("datasets/examples/") + name + ".json"))
        << name;
    const Scenario scenario =
        ReadScenarioFile(testing::SourcePath("datasets/scenarios/") + name + ".json");
    EXPECT_NO_THROW(Simulate(scenario).Check(name)) << name;
  }
  // The real data beside the project, where it is present (../shared/realdata).
  namespace fs = std::filesystem;
  const fs::path realdata = fs::path(GROUNDCAL_SOURCE_DIR) / ".." / "shared" / "realdata";
  if (fs::is_directory(realdata)) {
    int datasets = 0;
    for (const auto& entry : fs::recursive_directory_iterator(realdata)) {
      const std::string file = entry.path().filename().string();
      if (entry.path().parent_path().filename() != "groundcal") continue;
      if (file.rfind("dataset", 0) == 0) {
        EXPECT_NO_THROW(ReadDatasetFile(entry.path().string())) << entry.path();
        ++datasets;
      } else if (file.rfind("result", 0) == 0) {
        EXPECT_NO_THROW(ReadResultFile(entry.path().string())) << entry.path();
      }
    }
    EXPECT_GE(datasets, 5);
  }
}

TEST(ResultCheck, InMemoryResultsBreakTheFileRules) {
  Result good;
  good.method = "closed_form";
  FrameResult frame;
  frame.id = "0";
  frame.ok = true;
  frame.pose = {1.0, -10.0, 0.5, 0.6, 0.3, std::nullopt};
  good.frames = {frame};
  good.UpdateCounts();
  good.Check();
  const struct {
    const char* name;
    std::function<void(Result*)> edit;
    const char* expected;
  } cases[] = {
      {"empty method", [](Result* r) { r->method.clear(); }, "<result>: method: must not be empty"},
      {"NaN pose", [](Result* r) { r->frames[0].pose.roll = kNaN; },
       "<result>: frames[0].pose.roll: must be finite, got nan"},
      {"negative sigma",
       [](Result* r) { r->frames[0].sigma = GroundPose{0.1, 0.1, -0.1, 0.01, 0.01, std::nullopt}; },
       "<result>: frames[0].sigma.roll: must be >= 0, got -0.1"},
      {"NaN sigma",
       [](Result* r) { r->frames[0].sigma = GroundPose{kNaN, 0.1, 0.1, 0.01, 0.01, std::nullopt}; },
       "<result>: frames[0].sigma.yaw: must be finite, got nan"},
      {"duplicate id", [](Result* r) { r->frames.push_back(r->frames[0]); },
       "<result>: frames[1].id: frame id \"0\" is also frames[0]: ids must be unique"},
      {"warnings on a failed frame",
       [](Result* r) {
         r->frames[0].ok = false;
         r->frames[0].warnings = {"w"};
       },
       "<result>: frames[0].warnings: allowed only when status is \"ok\""},
      {"unknown unobservable",
       [](Result* r) {
         r->mount = r->frames[0].pose;
         r->mount_unobservable = {"yaw", "heading"};
       },
       "<result>: mount.unobservable[1]: expected one of yaw, pitch, roll, height, lateral"},
      {"mount sigma without mount", [](Result* r) { r->mount_sigma = r->frames[0].pose; },
       "<result>: mount.sigma: a result without a mount has no mount sigma"},
      {"zero fx",
       [](Result* r) {
         r->intrinsics = Result::Intrinsics{0.0, 500.0, 320.0, 240.0};
       },
       "<result>: intrinsics.fx: must be > 0, got 0.0"},
      {"one offset",
       [](Result* r) {
         r->line_offsets = {{"lanes", {0.0}}};
       },
       "<result>: line_offsets.lanes: expected an array of at least 2 elements, got 1"},
      {"negative count", [](Result* r) { r->summary.failed = -1; },
       "<result>: summary.failed: must be >= 0, got -1"},
  };
  for (const auto& c : cases) {
    Result r = good;
    c.edit(&r);
    const std::string message = CheckError([&] { r.Check(); });
    EXPECT_EQ(message.rfind(c.expected, 0), 0u) << c.name << ": " << message;
  }
}

// The checks print numbers as the readers do (nlohmann's shortest form).
TEST(CheckUtil, NumbersAsTheReadersPrintThem) {
  const std::vector<double> values = {
      0.0,      -0.0,    0.1,     -1.22,     475.0,     1e300,          1e-300,
      5e-324,   DBL_MIN, DBL_MAX, 1e-4,      1e-5,      1.5e-5,         123456.0,
      1e15,     1e16,    1e-12,   2000000.0, 1.0 / 3.0, 4.000000000001, 9007199254740993.0,
      0.0009999};
  for (const double v : values) {
    EXPECT_EQ(internal::FormatDouble(v), internal::FormatNumber(v)) << v;
  }
  EXPECT_EQ(internal::FormatDouble(kNaN), "nan");
  EXPECT_EQ(internal::FormatDouble(-INFINITY), "-inf");
  // Random bit patterns: both forms read back to the same double, and are the same text but in
  // the rare cases where nlohmann's Grisu2 writes a digit more than the shortest form
  // (std::to_chars) needs: 2.387155225747177e+174 for 2.3871552257471772e+174.
  std::mt19937_64 rng(11);
  int differ = 0;
  constexpr int kNumbers = 100000;
  for (int k = 0; k < kNumbers; ++k) {
    const std::uint64_t bits = rng();
    double v = 0.0;
    std::memcpy(&v, &bits, sizeof(v));
    if (!std::isfinite(v)) continue;
    const std::string ours = internal::FormatDouble(v);
    ASSERT_EQ(std::strtod(ours.c_str(), nullptr), v) << ours;
    if (ours != internal::FormatNumber(v) && differ++ == 0) {
      std::cout << "e.g. " << ours << " (FormatDouble), " << internal::FormatNumber(v)
                << " (nlohmann)\n";
    }
  }
  // Measured: 144 of 100 000.
  EXPECT_LT(differ, kNumbers / 200) << differ << " differ";
}

}  // namespace
}  // namespace groundcal
