// Tests of the result reader and writer (dataset-format.md, "Result").
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/result.h"
#include "test_util.h"

namespace groundcal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::uint64_t Bits(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits;
}

// The example of dataset-format.md, as printed there.
const char kDocumentationExample[] = R"({
  "format": "groundcal-result",
  "version": 1,
  "dataset": "path/or/name",
  "method": "closed_form",
  "frames": [
    {"id": "000000", "status": "ok",
     "pose": {"yaw": 1.0, "pitch": -10.0, "roll": 0.5, "height": 0.6, "lateral": 0.3},
     "sigma": {"yaw": 0.02, "pitch": 0.02, "roll": 0.07, "height": 0.002, "lateral": 0.0025},
     "rms_px": 0.49},
    {"id": "000001", "status": "error", "error": "lines are parallel in the image: vanishing point at infinity"}
  ],
  "mount": {"yaw": 1.0, "pitch": -10.0, "roll": 0.5, "height": 0.6, "lateral": 0.3},
  "summary": {"frames": 2, "ok": 1, "failed": 1, "seconds": 0.001}
})";

std::string Replace(const std::string& text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "\"" << from << "\" is not in the text";
  if (at == std::string::npos) return text;
  return text.substr(0, at) + to + text.substr(at + from.size());
}

Result ReadText(const std::string& text) {
  std::istringstream in(text);
  return ReadResult(in, "r.json");
}

std::string WriteText(const Result& result) {
  std::ostringstream out;
  WriteResult(result, out);
  return out.str();
}

TEST(ResultIo, DocumentationExampleParses) {
  const Result result = ReadText(kDocumentationExample);
  EXPECT_EQ(result.dataset, "path/or/name");
  EXPECT_EQ(result.method, "closed_form");
  ASSERT_EQ(result.frames.size(), 2u);
  const FrameResult& ok = result.frames[0];
  EXPECT_EQ(ok.id, "000000");
  EXPECT_TRUE(ok.ok);
  EXPECT_EQ(ok.pose.pitch, -10.0);
  EXPECT_EQ(ok.pose.lateral, 0.3);
  EXPECT_FALSE(ok.pose.x.has_value());
  ASSERT_TRUE(ok.sigma.has_value());
  EXPECT_EQ(ok.sigma->roll, 0.07);
  EXPECT_EQ(ok.rms_px, 0.49);
  EXPECT_FALSE(ok.inliers.has_value());
  EXPECT_FALSE(ok.pose_closed_form.has_value());
  const FrameResult& failed = result.frames[1];
  EXPECT_FALSE(failed.ok);
  EXPECT_EQ(failed.error, "lines are parallel in the image: vanishing point at infinity");
  ASSERT_TRUE(result.mount.has_value());
  EXPECT_EQ(result.mount->height, 0.6);
  EXPECT_FALSE(result.mount_sigma.has_value());
  EXPECT_EQ(result.summary.frames, 2);
  EXPECT_EQ(result.summary.ok, 1);
  EXPECT_EQ(result.summary.failed, 1);
  EXPECT_EQ(result.summary.seconds, 0.001);
}

// What a writer must not write is what the reader refuses: ImplausiblePose says it in words, and
// a pose it passes reads back.
TEST(ResultIo, ImplausiblePoseIsWhatTheReaderRefuses) {
  GroundPose pose;
  pose.yaw = 1.0;
  pose.pitch = -7.0;
  pose.roll = 0.5;
  pose.height = 1.4;
  pose.lateral = 0.2;
  EXPECT_EQ(ImplausiblePose(pose), "");
  Result result;
  FrameResult frame;
  frame.id = "a";
  frame.ok = true;
  result.frames.push_back(frame);
  for (const auto& [field, value, words] :
       {std::tuple<double GroundPose::*, double, const char*>{&GroundPose::height, -1.0, "height"},
        {&GroundPose::height, 2e6, "height"},
        {&GroundPose::pitch, 100.0, "pitch"},
        {&GroundPose::yaw, 400.0, "yaw"},
        {&GroundPose::lateral, 1e16, "lateral"}}) {
    GroundPose bad = pose;
    bad.*field = value;
    const std::string why = ImplausiblePose(bad);
    EXPECT_NE(why.find(words), std::string::npos) << why;
    result.frames[0].pose = bad;
    result.UpdateCounts();
    std::stringstream text;
    WriteResult(result, text);
    EXPECT_THROW(ReadResult(text), InputError) << words;
  }
}

TEST(ResultIo, UpdateCounts) {
  Result result;
  result.frames.resize(5);
  result.frames[1].ok = true;
  result.frames[3].ok = true;
  result.summary.seconds = 2.5;
  result.UpdateCounts();
  EXPECT_EQ(result.summary.frames, 5);
  EXPECT_EQ(result.summary.ok, 2);
  EXPECT_EQ(result.summary.failed, 3);
  EXPECT_EQ(result.summary.seconds, 2.5);  // left alone
}

GroundPose Pose(double yaw, double pitch, double roll, double height, double lateral) {
  GroundPose pose;
  pose.yaw = yaw;
  pose.pitch = pitch;
  pose.roll = roll;
  pose.height = height;
  pose.lateral = lateral;
  return pose;
}

Result AwkwardResult() {
  Result result;
  result.dataset = "datasets/examples/\"quoted\" \xc3\xa9t\xc3\xa9.json";  // UTF-8 and quotes
  result.method = "refined";
  FrameResult a;
  a.id = "000000";
  a.ok = true;
  a.pose = Pose(1.0 / 3.0, -0.0, 1e-300, 5e-324, -2.0 / 3.0);
  a.pose.x = 0.1;
  // Awkward but plausible poses (Result::Check); the extremes go into the sigma.
  a.pose_closed_form =
      Pose(0.30000000000000004, std::nextafter(-90.0, 0.0), -359.99999999999994, DBL_MIN, 4.35);
  a.sigma = Pose(0.0, 1e-17, DBL_MAX, 1e23, std::nextafter(0.0025, 1.0));
  a.sigma->x = 5e-324;
  a.rms_px = 1.0 / 7.0;
  a.inliers = 57;
  FrameResult b;
  b.id = "000001";
  b.ok = false;
  b.error = "lines are parallel in the image:\n\tvanishing point at infinity";
  FrameResult c;
  c.id = "000002";
  c.ok = false;
  c.error = "refinement diverged";
  c.pose_closed_form = Pose(1, 2, 3, 4, 5);  // the seed is still reported
  c.rms_px = 0.0;
  result.frames = {a, b, c};
  result.mount = Pose(1.0 / 3.0, -10.0, 0.5, 0.6, -0.0);
  result.mount->x = -1e-300;
  result.mount_sigma = Pose(0.1, 0.2, 0.3, 0.4, 0.5);
  result.UpdateCounts();
  result.summary.seconds = 1e-9 / 3.0;
  return result;
}

void ExpectSamePose(const GroundPose& a, const GroundPose& b, const std::string& what) {
  EXPECT_EQ(Bits(a.yaw), Bits(b.yaw)) << what;
  EXPECT_EQ(Bits(a.pitch), Bits(b.pitch)) << what;
  EXPECT_EQ(Bits(a.roll), Bits(b.roll)) << what;
  EXPECT_EQ(Bits(a.height), Bits(b.height)) << what;
  EXPECT_EQ(Bits(a.lateral), Bits(b.lateral)) << what;
  ASSERT_EQ(a.x.has_value(), b.x.has_value()) << what;
  if (a.x) {
    EXPECT_EQ(Bits(*a.x), Bits(*b.x)) << what;
  }
}

TEST(ResultIo, RoundTripIsBitForBit) {
  const Result original = AwkwardResult();
  const std::string text = WriteText(original);
  const Result read = ReadText(text);
  EXPECT_EQ(read.dataset, original.dataset);
  EXPECT_EQ(read.method, original.method);
  ASSERT_EQ(read.frames.size(), original.frames.size());
  for (std::size_t k = 0; k < read.frames.size(); ++k) {
    const FrameResult& a = original.frames[k];
    const FrameResult& b = read.frames[k];
    const std::string what = "frame " + std::to_string(k);
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.ok, b.ok);
    EXPECT_EQ(a.error, b.error);
    if (a.ok) ExpectSamePose(a.pose, b.pose, what + " pose");
    ASSERT_EQ(a.pose_closed_form.has_value(), b.pose_closed_form.has_value()) << what;
    if (a.pose_closed_form) ExpectSamePose(*a.pose_closed_form, *b.pose_closed_form, what);
    ASSERT_EQ(a.sigma.has_value(), b.sigma.has_value()) << what;
    if (a.sigma) ExpectSamePose(*a.sigma, *b.sigma, what + " sigma");
    ASSERT_EQ(a.rms_px.has_value(), b.rms_px.has_value()) << what;
    if (a.rms_px) {
      EXPECT_EQ(Bits(*a.rms_px), Bits(*b.rms_px)) << what;
    }
    EXPECT_EQ(a.inliers, b.inliers) << what;
  }
  ASSERT_TRUE(read.mount.has_value());
  ExpectSamePose(*original.mount, *read.mount, "mount");
  ASSERT_TRUE(read.mount_sigma.has_value());
  ExpectSamePose(*original.mount_sigma, *read.mount_sigma, "mount sigma");
  EXPECT_EQ(read.summary.frames, 3);
  EXPECT_EQ(read.summary.ok, 1);
  EXPECT_EQ(read.summary.failed, 2);
  EXPECT_EQ(Bits(read.summary.seconds), Bits(original.summary.seconds));
  EXPECT_EQ(WriteText(read), text);
  EXPECT_EQ(text.rfind("{\n  \"format\": \"groundcal-result\",\n  \"version\": 1,\n", 0), 0u)
      << text;
}

TEST(ResultIo, DocumentationExampleRoundTrips) {
  const Result original = ReadText(kDocumentationExample);
  const std::string text = WriteText(original);
  EXPECT_EQ(WriteText(ReadText(text)), text);
  // Failed frames carry no pose; absent optional fields are not written.
  EXPECT_EQ(text.find("pose_closed_form"), std::string::npos) << text;
  EXPECT_EQ(text.find("inliers"), std::string::npos) << text;
  EXPECT_EQ(text.find("\"x\""), std::string::npos) << text;
  EXPECT_EQ(text.find("\"pose\""), text.rfind("\"pose\"")) << text;
}

TEST(ResultIo, WriterRefusesWhatItCannotWrite) {
  struct Case {
    void (*edit)(Result*);
    const char* path;
  };
  const Case cases[] = {
      {[](Result* r) { r->frames[0].pose.yaw = NAN; }, "frames[0].pose.yaw"},
      {[](Result* r) { r->frames[0].pose.x = INFINITY; }, "frames[0].pose.x"},
      {[](Result* r) { r->frames[0].sigma->height = NAN; }, "frames[0].sigma.height"},
      {[](Result* r) { r->frames[2].pose_closed_form->roll = -INFINITY; },
       "frames[2].pose_closed_form.roll"},
      {[](Result* r) { r->frames[0].rms_px = NAN; }, "frames[0].rms_px"},
      {[](Result* r) { r->mount->lateral = NAN; }, "mount.lateral"},
      {[](Result* r) { r->mount_sigma->pitch = NAN; }, "mount.sigma.pitch"},
      {[](Result* r) { r->summary.seconds = NAN; }, "summary.seconds"},
      {[](Result* r) { r->mount.reset(); }, "mount.sigma"},
  };
  for (const Case& c : cases) {
    Result result = AwkwardResult();
    c.edit(&result);
    std::ostringstream out;
    try {
      WriteResult(result, out);
      ADD_FAILURE() << c.path << ": expected Error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(c.path), std::string::npos) << e.what();
    }
    EXPECT_TRUE(out.str().empty()) << c.path;
  }
}

TEST(ResultIo, FileRoundTrip) {
  const Result original = AwkwardResult();
  const std::string path = ::testing::TempDir() + "/result_io_test.json";
  WriteResultFile(original, path);
  std::ostringstream again;
  WriteResult(ReadResultFile(path), again);
  EXPECT_EQ(again.str(), WriteText(original));
  EXPECT_THROW(ReadResultFile("/nonexistent/groundcal/r.json"), InputError);
  EXPECT_THROW(WriteResultFile(original, "/nonexistent/groundcal/r.json"), Error);
}

TEST(ResultIo, MountMayCarryItsSigma) {
  const Result result =
      ReadText(Replace(kDocumentationExample, "\"lateral\": 0.3},\n  \"summary\"",
                       "\"lateral\": 0.3, \"x\": 2.0,\n    \"sigma\": {\"yaw\": 0.01, \"pitch\": "
                       "0.01, \"roll\": 0.02, "
                       "\"height\": 0.001, \"lateral\": 0.001}},\n  \"summary\""));
  ASSERT_TRUE(result.mount_sigma.has_value());
  EXPECT_EQ(result.mount_sigma->roll, 0.02);
  EXPECT_EQ(result.mount->x, 2.0);
}

struct Malformed {
  const char* name;
  std::string text;
  const char* expected;
};

TEST(ResultIo, MalformedResultsAreRefusedWithTheirPath) {
  const std::string base = kDocumentationExample;
  auto edit = [&base](const std::string& from, const std::string& to) {
    return Replace(base, from, to);
  };
  const std::vector<Malformed> cases = {
      {"truncated", base.substr(0, base.find("\"mount\"")), "r.json: (root): invalid JSON at line"},
      {"a dataset", edit("groundcal-result", "groundcal-dataset"),
       "format: expected \"groundcal-result\", got string \"groundcal-dataset\""},
      {"wrong version", edit("\"version\": 1", "\"version\": 3"), "version: unsupported version 3"},
      {"missing dataset", edit("\"dataset\": \"path/or/name\",", ""),
       "dataset: missing required key"},
      {"empty method", edit("\"closed_form\"", "\"\""), "method: must not be empty"},
      {"unknown status", edit("\"status\": \"ok\"", "\"status\": \"fine\""),
       "frames[0].status: expected \"ok\" or \"error\", got string \"fine\""},
      {"ok without pose", edit("\"pose\": {", "\"x-pose\": {"),
       "frames[0].pose: missing required key"},
      {"error without reason", edit("\"error\": \"lines", "\"x-error\": \"lines"),
       "frames[1].error: missing required key"},
      {"pose on a failed frame",
       edit("\"status\": \"error\",", "\"status\": \"error\", \"pose\": {\"yaw\": 0},"),
       "frames[1].pose: allowed only when status is \"ok\""},
      {"error on a good frame",
       edit("\"status\": \"ok\",", "\"status\": \"ok\", \"error\": \"no\","),
       "frames[0].error: allowed only when status is \"error\""},
      {"pose without lateral",
       edit("\"height\": 0.6, \"lateral\": 0.3},\n     \"sigma\"",
            "\"height\": 0.6},\n     \"sigma\""),
       "frames[0].pose.lateral: missing required key"},
      {"pose NaN string", edit("\"yaw\": 1.0", "\"yaw\": \"NaN\""),
       "frames[0].pose.yaw: expected a number"},
      {"negative sigma", edit("\"roll\": 0.07", "\"roll\": -0.07"),
       "frames[0].sigma.roll: must be >= 0"},
      {"rms as string", edit("\"rms_px\": 0.49", "\"rms_px\": \"0.49\""),
       "frames[0].rms_px: expected a number"},
      {"fractional inliers", edit("\"rms_px\": 0.49", "\"rms_px\": 0.49, \"inliers\": 1.5"),
       "frames[0].inliers: expected an integer"},
      {"negative inliers", edit("\"rms_px\": 0.49", "\"rms_px\": 0.49, \"inliers\": -1"),
       "frames[0].inliers: must be >= 0"},
      {"duplicate frame id", edit("\"id\": \"000001\"", "\"id\": \"000000\""),
       "frames[1].id: frame id \"000000\" is also frames[0]"},
      {"unknown frame key", edit("\"rms_px\": 0.49", "\"rms_px\": 0.49, \"rms\": 1"),
       "frames[0].rms: unknown key"},
      {"unknown mount key",
       edit("\"lateral\": 0.3},\n  \"summary\"",
            "\"lateral\": 0.3, \"sigmas\": {}},\n  \"summary\""),
       "mount.sigmas: unknown key"},
      {"mount sigma incomplete",
       edit("\"lateral\": 0.3},\n  \"summary\"",
            "\"lateral\": 0.3, \"sigma\": {\"yaw\": 1}},\n  \"summary\""),
       "mount.sigma.pitch: missing required key"},
      {"missing summary", edit("\"summary\"", "\"x-summary\""), "summary: missing required key"},
      {"negative seconds", edit("\"seconds\": 0.001", "\"seconds\": -0.001"),
       "summary.seconds: must be >= 0"},
      {"summary count as float", edit("\"ok\": 1,", "\"ok\": 1.0,"),
       "summary.ok: expected an integer"},
      {"overflow", edit("\"seconds\": 0.001", "\"seconds\": 1e999"),
       "summary.seconds: invalid JSON at line"},
      {"unknown top-level key", edit("\"method\"", "\"comment\": 1, \"method\""),
       "r.json: comment: unknown key"},
      {"frames not an array", edit("\"frames\": [", "\"frames\": {\"a\": 1}, \"x-f\": ["),
       "frames: expected an array, got an object"},
  };
  for (const Malformed& c : cases) {
    try {
      ReadText(c.text);
      ADD_FAILURE() << c.name << ": expected InputError containing \"" << c.expected << "\"";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind("r.json: ", 0), 0u) << c.name << ": " << message;
      EXPECT_NE(message.find(c.expected), std::string::npos)
          << c.name << ": expected \"" << c.expected << "\" in\n  " << message;
    }
  }
  // Keys of the users' own are accepted.
  EXPECT_NO_THROW(ReadText(edit("\"rms_px\": 0.49", "\"rms_px\": 0.49, \"x-gpu\": \"none\"")));
}

}  // namespace
}  // namespace groundcal

namespace groundcal {
namespace {

TEST(ResultIo, RefinedSharedBlocksAndUnobservableMountRoundTrip) {
  Result r;
  r.dataset = "d.json";
  r.method = "refined";
  FrameResult f;
  f.id = "0";
  f.ok = true;
  f.pose = GroundPose{1.0, -10.0, 0.5, 0.6, 0.3, {}};
  r.frames.push_back(f);
  r.mount = f.pose;
  r.mount_sigma = GroundPose{kNaN, 0.05, 0.06, 0.002, kNaN, {}};
  r.mount_unobservable = {"yaw", "lateral"};
  r.intrinsics = Result::Intrinsics{481.5, 479.25, 320.125, 239.0625};
  r.line_offsets = {{"lanes", {-1.22, 0.0, 1.2987654321}}};
  r.UpdateCounts();
  std::stringstream text;
  WriteResult(r, text);
  EXPECT_NE(text.str().find("\"unobservable\": [\"yaw\", \"lateral\"]"), std::string::npos);
  // The held numbers' sigma is not 0 but unknown: null.
  EXPECT_NE(text.str().find("\"sigma\": {\"yaw\": null, \"pitch\": 0.05"), std::string::npos)
      << text.str();
  EXPECT_NE(text.str().find("\"lateral\": null}"), std::string::npos) << text.str();
  const Result back = ReadResult(text, "r.json");
  EXPECT_EQ(back.mount_unobservable, r.mount_unobservable);
  ASSERT_TRUE(back.mount_sigma.has_value());
  EXPECT_TRUE(std::isnan(back.mount_sigma->yaw));
  EXPECT_TRUE(std::isnan(back.mount_sigma->lateral));
  EXPECT_EQ(back.mount_sigma->pitch, 0.05);
  ASSERT_TRUE(back.intrinsics.has_value());
  EXPECT_EQ(back.intrinsics->fy, 479.25);
  ASSERT_EQ(back.line_offsets.size(), 1u);
  EXPECT_EQ(back.line_offsets[0].second[2], 1.2987654321);
  std::stringstream again;
  WriteResult(back, again);
  EXPECT_EQ(again.str(), text.str());
  // Files of the earlier version left the held numbers' keys out: read as NaN too.
  const std::string old =
      Replace(Replace(text.str(), "\"yaw\": null, ", ""), ", \"lateral\": null}", "}");
  const Result back_old = ReadText(old);
  EXPECT_TRUE(std::isnan(back_old.mount_sigma->yaw));
  EXPECT_TRUE(std::isnan(back_old.mount_sigma->lateral));
  EXPECT_EQ(WriteText(back_old), text.str());
  // A sigma for a number listed as unobservable is refused.
  std::stringstream in(Replace(text.str(), "\"yaw\": null", "\"yaw\": 0.1"));
  try {
    ReadResult(in, "r.json");
    ADD_FAILURE() << "accepted a sigma for an unobservable number";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("r.json: mount.sigma.yaw: is listed as unobservable"),
              std::string::npos)
        << e.what();
  }
  // null for a number the data observed is refused, in the mount's sigma and a frame's.
  const std::string pitch_null = Replace(text.str(), "\"pitch\": 0.05", "\"pitch\": null");
  try {
    ReadText(pitch_null);
    ADD_FAILURE() << "accepted a null sigma for an observed number";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("r.json: mount.sigma.pitch: null (not observed) is only "
                                         "for a number listed in mount.unobservable"),
              std::string::npos)
        << e.what();
  }
  const std::string frame_null = Replace(kDocumentationExample, "\"roll\": 0.07", "\"roll\": null");
  try {
    ReadText(frame_null);
    ADD_FAILURE() << "accepted a null sigma in a frame";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("r.json: frames[0].sigma.roll: expected a number"),
              std::string::npos)
        << e.what();
  }
  // In memory: a held number's sigma is NaN, never a number (0 was the old stand-in), and an
  // observed one's is never NaN.
  Result zero = r;
  zero.mount_sigma->yaw = 0.0;
  try {
    zero.Check("r.json");
    ADD_FAILURE() << "accepted sigma 0 for a held number";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "r.json: mount.sigma.yaw: is listed in mount.unobservable, so its sigma is NaN (not "
              "observed), got 0.0");
  }
  Result nan = r;
  nan.mount_sigma->pitch = kNaN;
  try {
    nan.Check("r.json");
    ADD_FAILURE() << "accepted a NaN sigma for an observed number";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "r.json: mount.sigma.pitch: NaN (not observed) is only for a number listed in "
              "mount.unobservable");
  }
}

// Poses a reader accepts are plausible, as a dataset's truth must be (issue #27: export wrote
// heights of -1, 0 and 1e300, a pitch of 200 deg and a yaw of 1e308 into a robot's transform).
TEST(ResultIo, ImplausiblePosesAreRefusedWithTheirPath) {
  const std::string base = kDocumentationExample;
  const std::string frame_pose = "\"yaw\": 1.0, \"pitch\": -10.0, \"roll\": 0.5, \"height\": 0.6";
  const std::string mount_pose = "\"mount\": {\"yaw\": 1.0, \"pitch\": -10.0";
  const struct {
    const char* name;
    std::string from, to;
    const char* expected;
  } cases[] = {
      {"height -1", "\"height\": 0.6, \"lateral\": 0.3},\n     \"sigma\"",
       "\"height\": -1, \"lateral\": 0.3},\n     \"sigma\"",
       "r.json: frames[0].pose.height: must be > 0, got -1.0"},
      {"height 0", "\"height\": 0.6, \"lateral\": 0.3},\n     \"sigma\"",
       "\"height\": 0, \"lateral\": 0.3},\n     \"sigma\"",
       "r.json: frames[0].pose.height: must be > 0, got 0.0"},
      {"height 1e300", "\"height\": 0.6, \"lateral\": 0.3},\n     \"sigma\"",
       "\"height\": 1e300, \"lateral\": 0.3},\n     \"sigma\"",
       "r.json: frames[0].pose.height: a ground length of 1e+300 m is beyond 1000000.0 m"},
      {"pitch 200", frame_pose, "\"yaw\": 1.0, \"pitch\": 200, \"roll\": 0.5, \"height\": 0.6",
       "r.json: frames[0].pose.pitch: must be within [-90.0, 90.0] deg, got 200.0"},
      {"pitch -90.5", frame_pose, "\"yaw\": 1.0, \"pitch\": -90.5, \"roll\": 0.5, \"height\": 0.6",
       "r.json: frames[0].pose.pitch: must be within [-90.0, 90.0] deg, got -90.5"},
      {"yaw 1e308", frame_pose, "\"yaw\": 1e308, \"pitch\": -10.0, \"roll\": 0.5, \"height\": 0.6",
       "r.json: frames[0].pose.yaw: must be within [-360.0, 360.0] deg, got 1e+308"},
      {"roll -400", frame_pose, "\"yaw\": 1.0, \"pitch\": -10.0, \"roll\": -400, \"height\": 0.6",
       "r.json: frames[0].pose.roll: must be within [-360.0, 360.0] deg, got -400.0"},
      {"lateral 1e300", "\"lateral\": 0.3},\n     \"sigma\"",
       "\"lateral\": 1e300},\n     \"sigma\"",
       "r.json: frames[0].pose.lateral: a ground length of 1e+300 m is beyond"},
      {"x 1e16", "\"lateral\": 0.3},\n     \"sigma\"",
       "\"lateral\": 0.3, \"x\": 1e16},\n     \"sigma\"",
       "r.json: frames[0].pose.x: a ground length of 1e+16 m is beyond"},
      {"mount height -1", "\"height\": 0.6, \"lateral\": 0.3},\n  \"summary\"",
       "\"height\": -1, \"lateral\": 0.3},\n  \"summary\"",
       "r.json: mount.height: must be > 0, got -1.0"},
      {"mount pitch 200", mount_pose, "\"mount\": {\"yaw\": 1.0, \"pitch\": 200",
       "r.json: mount.pitch: must be within [-90.0, 90.0] deg, got 200.0"},
      {"mount yaw 1e308", mount_pose, "\"mount\": {\"yaw\": 1e308, \"pitch\": -10.0",
       "r.json: mount.yaw: must be within [-360.0, 360.0] deg, got 1e+308"},
      {"closed-form seed", "\"rms_px\": 0.49",
       "\"rms_px\": 0.49, \"pose_closed_form\": {\"yaw\": 1.0, \"pitch\": -10.0, \"roll\": 0.5, "
       "\"height\": 0, \"lateral\": 0.3}",
       "r.json: frames[0].pose_closed_form.height: must be > 0, got 0.0"},
  };
  for (const auto& c : cases) {
    try {
      ReadText(Replace(base, c.from, c.to));
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(c.expected, 0), 0u) << c.name << ": " << e.what();
    }
  }
  // The edges of the plausible range are accepted: a camera looking straight down, a yaw of a
  // full turn.
  EXPECT_NO_THROW(ReadText(
      Replace(base, frame_pose, "\"yaw\": -360, \"pitch\": -90, \"roll\": 360, \"height\": 0.6")));
}

// The frame-by-frame writer (solve's) against WriteResult, byte for byte: `result`'s frames given
// one at a time, the rest at the end.
std::string Streamed(const Result& result) {
  std::ostringstream out;
  ResultWriter writer(result.dataset, result.method, out);
  for (const FrameResult& frame : result.frames) writer.Add(frame);
  EXPECT_EQ(writer.frames(), result.frames.size());
  Result rest = result;
  rest.frames.clear();
  writer.Finish(rest);
  return out.str();
}

TEST(ResultWriter, WritesWhatWriteResultWritesFrameByFrame) {
  std::vector<std::pair<std::string, Result>> results;
  // solve's results on the examples, with failed frames and warnings (situation c needs a known
  // lateral: most frames fail) and without.
  for (const std::string name : {"paper_track", "floor_grid", "undulating_road"}) {
    const Dataset d = ReadDatasetFile(testing::SourcePath("datasets/examples/" + name + ".json"));
    results.emplace_back(name, SolveDataset(d, {}, name + ".json"));
    ClosedFormOptions c;
    c.situation = Situation::kC;
    results.emplace_back(name + " c", SolveDataset(d, c, name + ".json"));
  }
  // The refined results of the fuzzers' seeds (mount, sigma, unobservable, shared blocks).
  for (const std::string seed :
       {"closed-form", "all-failed", "refined-mount", "refined-per-frame"}) {
    results.emplace_back(
        seed, ReadResultFile(testing::SourcePath("tests/data/fuzz/result/seed-" + seed + ".json")));
  }
  results.emplace_back("awkward", AwkwardResult());
  results.emplace_back("documentation", ReadText(kDocumentationExample));
  // Small enough for one line of frames, and none at all (every frame rejected).
  Result tiny;
  tiny.dataset = "d";
  tiny.method = "m";
  FrameResult f;
  f.id = "0";
  f.error = "e";
  tiny.frames = {f};
  tiny.UpdateCounts();
  results.emplace_back("tiny", tiny);
  tiny.frames.clear();
  tiny.UpdateCounts();
  results.emplace_back("empty", tiny);
  int failed_frames = 0, several_lines = 0;
  for (const auto& [name, result] : results) {
    EXPECT_EQ(Streamed(result), WriteText(result)) << name;
    for (const FrameResult& frame : result.frames) failed_frames += frame.ok ? 0 : 1;
    several_lines += result.frames.size() > 10 ? 1 : 0;
  }
  EXPECT_GT(failed_frames, 10);  // the cases hold what they are meant to
  EXPECT_GE(several_lines, 3);
  std::ostringstream one_line;
  WriteResult(results.back().second, one_line);
  EXPECT_NE(one_line.str().find("\"frames\": []"), std::string::npos) << one_line.str();

  // A number it cannot write throws, as WriteResult does.
  Result bad = AwkwardResult();
  bad.frames[0].pose.yaw = std::nan("");
  EXPECT_THROW(Streamed(bad), Error);
}

}  // namespace
}  // namespace groundcal
