// Tests of the evaluation against truth (groundcal/evaluation.h): the rows of a result, the
// ground-point errors, the statistics per method and parameter, and their tables.
#include "groundcal/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "fixtures/worked_example.h"
#include "groundcal/error.h"

namespace groundcal {
namespace {

Dataset WorkedExampleDataset(const std::vector<std::string>& ids_with_truth,
                             const std::vector<std::string>& ids_without_truth = {}) {
  Dataset d;
  d.camera = fixtures::WorkedExampleCamera();
  LineSet lanes;
  lanes.name = "lanes";
  lanes.offsets = {-1.5, 0.0, 1.5};
  d.line_sets = {lanes};
  // Lines that pass Dataset::Check (Evaluate checks what it is given); the evaluation reads only
  // the camera and the truth.
  const auto frame = [&](const std::string& id) {
    Frame f;
    f.id = id;
    for (int k = 0; k < 3; ++k) {
      f.lines.push_back({"lanes", k, {{100.0 + 100 * k, 400.0}, {300.0 + 20 * k, 250.0}}});
    }
    return f;
  };
  for (const std::string& id : ids_with_truth) {
    Frame f = frame(id);
    f.truth = fixtures::WorkedExamplePose();
    d.frames.push_back(f);
  }
  for (const std::string& id : ids_without_truth) d.frames.push_back(frame(id));
  return d;
}

GroundPose Shifted(GroundPose pose, PoseParameter parameter, double by) {
  Get(pose, parameter) += by;
  return pose;
}

TEST(PoseErrorGet, GivesEachComponent) {
  PoseError e;
  e.yaw = 1.0;
  e.pitch = 2.0;
  e.roll = 3.0;
  e.height = 4.0;
  e.lateral = 5.0;
  for (const PoseParameter p : kAllPoseParameters) EXPECT_EQ(Get(e, p), Index(p) + 1.0);
}

TEST(EvaluatePose, TheTruthHasNoError) {
  const Dataset d = WorkedExampleDataset({"0"});
  const GroundPose truth = fixtures::WorkedExamplePose();
  const FrameEvaluation f = EvaluatePose(d, truth, truth);
  EXPECT_TRUE(f.ok);
  for (const PoseParameter p : kAllPoseParameters) EXPECT_EQ(Get(f.error, p), 0.0);
  ASSERT_EQ(f.ground_points.size(), 20u);  // 2 to 20 m, all seen by the worked example's camera
  EXPECT_NEAR(f.ground_rms, 0.0, 1e-9);
  EXPECT_NEAR(f.ground_far, 0.0, 1e-9);
}

TEST(EvaluatePose, GroundErrorsAreTheRmsAndTheFarthestPoints) {
  const Dataset d = WorkedExampleDataset({"0"});
  const GroundPose truth = fixtures::WorkedExamplePose();
  const GroundPose estimate = Shifted(truth, PoseParameter::kHeight, 0.01);
  const FrameEvaluation f = EvaluatePose(d, truth, estimate);
  EXPECT_NEAR(f.error.height, 0.01, 1e-12);
  ASSERT_FALSE(f.ground_points.empty());
  double sum = 0.0;
  for (const GroundPointError& p : f.ground_points) {
    EXPECT_TRUE(p.ok);
    sum += p.error * p.error;
  }
  EXPECT_EQ(f.ground_rms, std::sqrt(sum / f.ground_points.size()));
  EXPECT_EQ(f.ground_far, f.ground_points.back().error);
  EXPECT_GT(f.ground_far, f.ground_points.front().error);  // a height error grows with distance
}

TEST(EvaluatePose, GroundErrorsAreNanWhenAPointMissesTheGround) {
  // Pitched up by 3 deg, the estimate sees the farthest points (1.7 deg below the true horizon)
  // above its horizon.
  const Dataset d = WorkedExampleDataset({"0"});
  const GroundPose truth = fixtures::WorkedExamplePose();
  const FrameEvaluation f = EvaluatePose(d, truth, Shifted(truth, PoseParameter::kPitch, 3.0));
  EXPECT_FALSE(f.ground_points.back().ok);
  EXPECT_TRUE(std::isnan(f.ground_rms));
  EXPECT_TRUE(std::isnan(f.ground_far));
}

TEST(Evaluate, GivesARowPerFrameAndEstimateInTheResultsOrder) {
  const Dataset d = WorkedExampleDataset({"a", "b"}, {"c"});
  const GroundPose truth = fixtures::WorkedExamplePose();
  Result r;
  r.method = "refined";
  FrameResult c;  // without truth: counted, no row
  c.id = "c";
  c.ok = true;
  c.pose = truth;
  FrameResult b;  // failed
  b.id = "b";
  b.error = "too few lines";
  FrameResult a;  // refined, with its closed-form seed
  a.id = "a";
  a.ok = true;
  a.pose = Shifted(truth, PoseParameter::kYaw, 0.5);
  a.pose_closed_form = Shifted(truth, PoseParameter::kYaw, -1.0);
  r.frames = {c, b, a};
  const Evaluation e = Evaluate(d, r, GroundPointOptions(), "r.json");
  EXPECT_EQ(e.without_truth, 1);
  ASSERT_EQ(e.frames.size(), 3u);
  EXPECT_EQ(e.frames[0].id, "b");
  EXPECT_EQ(e.frames[0].method, "refined");
  EXPECT_FALSE(e.frames[0].ok);
  EXPECT_EQ(e.frames[1].id, "a");
  EXPECT_EQ(e.frames[1].method, "closed_form");
  EXPECT_NEAR(e.frames[1].error.yaw, -1.0, 1e-12);
  EXPECT_EQ(e.frames[2].method, "refined");
  EXPECT_NEAR(e.frames[2].error.yaw, 0.5, 1e-12);
  EXPECT_TRUE(e.frames[2].ok);
  EXPECT_EQ(e.frames[2].truth.pitch, truth.pitch);
}

// A frame the dataset lacks has no truth to compare with: listed and left out, the others
// evaluated (issue #26: evaluate refused the whole result).
TEST(Evaluate, ListsAndLeavesOutAFrameThatIsNotInTheDataset) {
  const Dataset d = WorkedExampleDataset({"a"});
  Result r;
  r.method = "closed_form";
  r.frames.resize(2);
  r.frames[0].id = "zz";
  r.frames[1].id = "a";
  r.frames[1].ok = true;
  r.frames[1].pose = Shifted(fixtures::WorkedExamplePose(), PoseParameter::kPitch, 0.25);
  const Evaluation e = Evaluate(d, r, GroundPointOptions(), "r.json");
  EXPECT_EQ(e.not_in_dataset, std::vector<std::string>{"zz"});
  ASSERT_EQ(e.frames.size(), 1u);
  EXPECT_EQ(e.frames[0].id, "a");
  EXPECT_NEAR(e.frames[0].error.pitch, 0.25, 1e-12);
}

// The ground error leaves out what the estimate does not observe: an estimate without X (line
// sets in one direction) is back-projected from the truth's X, not the dataset's camera_x.
TEST(EvaluatePose, TheGroundErrorLeavesOutAnXTheEstimateHasNot) {
  Dataset d = WorkedExampleDataset({"a"});
  d.camera_x = 0.0;
  GroundPose truth = fixtures::WorkedExamplePose();
  truth.x = 3.0;  // the camera 3 m ahead of camera_x: nothing in one line set says so
  GroundPose estimate = truth;
  estimate.x.reset();
  const FrameEvaluation row = EvaluatePose(d, truth, estimate);
  EXPECT_TRUE(row.x_not_observed);
  EXPECT_NEAR(row.ground_rms, 0.0, 1e-9);
  EXPECT_NEAR(row.ground_far, 0.0, 1e-9);
  // An estimate with its own X keeps its X error in the ground error.
  estimate.x = 0.0;
  const FrameEvaluation with_x = EvaluatePose(d, truth, estimate);
  EXPECT_FALSE(with_x.x_not_observed);
  EXPECT_NEAR(with_x.ground_rms, 3.0, 1e-9);
  // Counted per solved frame in Evaluate.
  d.frames[0].truth = truth;
  Result r;
  r.method = "closed_form";
  r.frames.resize(1);
  r.frames[0].id = "a";
  r.frames[0].ok = true;
  r.frames[0].pose = truth;
  r.frames[0].pose.x.reset();
  EXPECT_EQ(Evaluate(d, r).x_not_observed, 1);
}

// Library users get the readers' checks: a result or a dataset that the readers would refuse.
TEST(Evaluate, ChecksTheResultAndTheDataset) {
  Dataset d = WorkedExampleDataset({"a"});
  Result r;
  r.method = "closed_form";
  r.frames.resize(1);
  r.frames[0].id = "a";
  r.frames[0].ok = true;
  r.frames[0].pose = fixtures::WorkedExamplePose();
  r.frames[0].pose.height = std::nan("");
  try {
    Evaluate(d, r, GroundPointOptions(), "r.json");
    FAIL() << "a NaN height was evaluated";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("r.json: frames[0].pose.height: must be finite", 0), 0u)
        << e.what();
  }
  r.frames[0].pose.height = 1.0;
  d.camera.fx = -1.0;
  try {
    Evaluate(d, r, GroundPointOptions(), "r.json");
    FAIL() << "a negative focal length was evaluated";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "<dataset>: camera.fx: must be > 0, got -1.0");
  }
}

FrameEvaluation Row(const std::string& method, double yaw, double ground) {
  FrameEvaluation f;
  f.method = method;
  f.ok = true;
  f.error.yaw = yaw;
  f.ground_rms = f.ground_far = ground;
  return f;
}

TEST(Summarize, GivesSevenParametersPerMethodInTheOrderTheyAppear) {
  FrameEvaluation failed;
  failed.method = "x";  // not solved: no method of its own
  const std::vector<FrameEvaluation> rows = {failed, Row("b", 1.0, 0.1), Row("a", 2.0, 0.2),
                                             Row("b", -3.0, std::nan(""))};
  const std::vector<ParameterSummary> s = Summarize(rows);
  ASSERT_EQ(s.size(), 14u);
  const char* names[] = {"yaw", "pitch", "roll", "height", "lateral", "ground", "ground@far"};
  const char* units[] = {"deg", "deg", "deg", "m", "m", "m", "m"};
  const int digits[] = {4, 4, 4, 5, 5, 4, 4};
  for (int k = 0; k < 7; ++k) {
    EXPECT_EQ(s[k].method, "b");
    EXPECT_EQ(s[7 + k].method, "a");
    EXPECT_EQ(s[k].parameter, names[k]);
    EXPECT_EQ(std::string(s[k].unit), units[k]);
    EXPECT_EQ(s[k].digits, digits[k]);
  }
  // yaw of b: 1 and -3.
  EXPECT_EQ(s[0].stats.count, 2);
  EXPECT_DOUBLE_EQ(s[0].stats.mean, -1.0);
  EXPECT_DOUBLE_EQ(s[0].stats.rms, std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(s[0].stats.median, 2.0);
  EXPECT_DOUBLE_EQ(s[0].stats.max, 3.0);
  // NaN ground errors are left out.
  EXPECT_EQ(s[5].stats.count, 1);
  EXPECT_DOUBLE_EQ(s[5].stats.mean, 0.1);
  EXPECT_EQ(s[7].stats.count, 1);
}

TEST(SummaryTables, CsvMarkdownAndText) {
  const std::vector<ParameterSummary> s = Summarize({Row("m", 0.25, 0.5)});
  std::ostringstream csv;
  WriteSummaryCsv(s, csv);
  std::istringstream lines(csv.str());
  std::string header, yaw, height;
  std::getline(lines, header);
  std::getline(lines, yaw);
  EXPECT_EQ(header, "method,parameter,unit,frames,mean,rms,median,p95,max");
  EXPECT_EQ(yaw, "m,yaw,deg,1,0.25,0.25,0.25,0.25,0.25");

  const std::string md = SummaryMarkdownTable(s).str();
  EXPECT_EQ(md.substr(0, md.find('\n', md.find('\n') + 1) + 1),
            "| method | parameter | frames | mean | RMS | median | p95 | max |\n"
            "|---|---|---|---|---|---|---|---|\n");
  EXPECT_NE(md.find("| m | yaw | 1 | 0.2500 | 0.2500 | 0.2500 | 0.2500 | 0.2500 |\n"),
            std::string::npos);
  EXPECT_NE(md.find("| m | height | 1 | 0.00000 |"), std::string::npos);

  std::ostringstream text;
  WriteSummaryText(s, text);
  std::istringstream text_lines(text.str());
  std::getline(text_lines, header);
  std::getline(text_lines, yaw);
  EXPECT_EQ(header,
            "method         parameter   frames        mean         rms      median         p95"
            "         max");
  EXPECT_EQ(yaw,
            "m              yaw              1      0.2500      0.2500      0.2500      0.2500"
            "      0.2500");
}

}  // namespace
}  // namespace groundcal
