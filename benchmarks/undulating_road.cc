// The paper's road experiment, extended: a car drives over an ISO 8608 road (the
// undulating_road scenario, class C, and the same drive over a class D road: the same seed, so
// the same road shape at twice the amplitude, the same wander and the same pixel noise). Per
// frame, the camera's true height, pitch and roll against:
//
//   opencv_static      the workshop calibration: cv::calibrateCamera on the scenario's
//                      checkerboard session at rest, one pose for the whole drive
//   closed_form        the closed form per frame, lines fitted with outlier rejection
//   height_from_row    the paper's dynamic height compensation: the angles calibrated once
//                      (the refined mount's yaw, pitch, roll), the height and lateral position
//                      per frame from the two points where one image row crosses the two lines
//                      nearest the camera (the row that sees the ground --row_distance m ahead)
//   refined_per_frame  Ceres refinement of each frame on its own (Cauchy loss)
//   refined_mount      the mount model: a static mount and the body motion per frame, Cauchy
//                      loss, temporal priors on the body motion
//
// Output in --out: undulating_road_series.csv (every method's pose per frame, and the truth),
// undulating_road.csv (error statistics per class, method and parameter, with the ground-point
// errors at 5, 10 and 20 m ahead) and undulating_road.md. Columns: benchmarks/README.md.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "bench_support.h"
#include "groundcal/baselines.h"
#include "groundcal/closed_form.h"
#include "groundcal/error.h"
#include "groundcal/height_from_row.h"
#include "groundcal/line_fit.h"
#include "groundcal/metrics.h"
#include "groundcal/projection.h"
#include "groundcal/refine.h"
#include "groundcal/simulator.h"

DEFINE_string(out, "", "output folder (created)");
DEFINE_string(scenario, "", "scenario (default: datasets/scenarios/undulating_road.json)");
DEFINE_string(classes, "C,D", "ISO 8608 road classes to drive over (A..H)");
DEFINE_int32(frames, 0, "frames of the drive (0: the scenario's)");
DEFINE_uint64(seed, 0, "seed of the simulation (0: the scenario's)");
DEFINE_double(row_distance, 6.0,
              "height_from_row: the image row that sees the ground this far ahead, m");
DEFINE_string(points_per_line, "10,20",
              "points observed per line and frame; each value is a run (the series CSV and plots "
              "are of the last)");
DEFINE_string(temporal_sigma, "0.3,0.6,1.0,0.015,0.05",
              "refined_mount: random-walk sigma per sqrt(s) of the body's yaw, pitch, roll (deg), "
              "height, lateral (m) on a class C road; scaled by 2 per class above C (and 1/2 per "
              "class below), as the road's amplitude is");

namespace groundcal::bench {
namespace {

const double kGroundDistances[] = {5.0, 10.0, 20.0};  // m ahead of the camera
constexpr int kHeight = Index(PoseParameter::kHeight);

struct MethodRun {
  std::string method;
  std::vector<std::optional<GroundPose>> poses;  // per frame
  std::string note;
};

MethodRun FromResult(const std::string& method, const Result& result) {
  MethodRun run{method, {}, ""};
  for (const FrameResult& f : result.frames) {
    run.poses.push_back(f.ok ? std::optional<GroundPose>(f.pose) : std::nullopt);
  }
  return run;
}

// The paper's dynamic height compensation with the angles of `calibrated`.
MethodRun HeightFromRowRun(const Dataset& dataset, const GroundPose& calibrated) {
  MethodRun run{"height_from_row", {}, ""};
  const Eigen::Matrix3d K = dataset.camera.K();
  const GroundFromCamera cal = GroundFromCamera::FromPose(calibrated, dataset.camera_x);
  const LineSet& set = dataset.line_sets.at(0);
  const Eigen::Vector3d ahead = cal.translation + FLAGS_row_distance * set.Direction();
  const auto row_pixel = ProjectGroundPoint(K, cal, Eigen::Vector2d(ahead.x(), ahead.y()));
  if (!row_pixel) throw InputError("--row_distance: the calibrated camera does not see that far");
  const double row = row_pixel->y();
  if (!(row >= 0.0 && row < dataset.camera.height)) {
    throw InputError("--row_distance: the ground " + Significant(FLAGS_row_distance, 3) +
                     " m ahead is at row " + Fixed(row, 0) + ", outside the image");
  }
  int failed = 0;
  for (const Frame& frame : dataset.frames) {
    std::optional<GroundPose> pose;
    try {
      const std::vector<LineSetView> views = FrameLineSetViews(dataset, frame, false);
      const LineSetView* view = nullptr;
      for (const LineSetView& v : views) {
        if (v.name == set.name) view = &v;
      }
      if (!view || view->offsets.size() < 2) throw DegenerateError("fewer than two lines");
      // The two observed lines nearest the camera's calibrated lateral position.
      std::vector<std::size_t> order(view->offsets.size());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      const double w = cal.translation.dot(set.Normal());
      std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return std::abs(view->offsets[a] - w) < std::abs(view->offsets[b] - w);
      });
      const std::size_t a = order[0], b = order[1];
      const Eigen::Vector3d line_a = FitLineRejectingOutliers(view->points[a], nullptr, 2.0);
      const Eigen::Vector3d line_b = FitLineRejectingOutliers(view->points[b], nullptr, 2.0);
      const HeightFromRowResult h =
          HeightFromRow(K, cal.rotation, set.Direction(), RowCrossing(line_a, row),
                        view->offsets[a], RowCrossing(line_b, row), view->offsets[b]);
      GroundPose p = calibrated;
      p.height = h.height;
      p.lateral = h.lateral;
      p.x.reset();
      pose = p;
    } catch (const DegenerateError& e) {
      if (failed++ == 0) LOG(WARNING) << "height_from_row, frame " << frame.id << ": " << e.what();
    }
    run.poses.push_back(pose);
  }
  return run;
}

struct ClassResult {
  char road_class;
  int points_per_line;
  std::uint64_t seed;
  Simulation sim;
  std::vector<MethodRun> runs;
  double seconds = 0.0;
};

// --temporal_sigma, checked: five numbers >= 0.
std::vector<double> TemporalSigma() {
  const std::vector<double> v = ParseNumberList(FLAGS_temporal_sigma, "--temporal_sigma");
  if (v.size() != 5) throw InputError("--temporal_sigma: give five numbers");
  for (double x : v) {
    if (!(x >= 0.0)) throw InputError("--temporal_sigma: must be >= 0");
  }
  return v;
}

ClassResult RunClass(const Scenario& base, char road_class, int points_per_line) {
  Scenario s = base;
  s.observation.points_per_line = points_per_line;
  s.road.type = RoadType::kIso8608;
  s.road.iso_class = road_class;
  if (FLAGS_seed != 0) s.seed = FLAGS_seed;
  if (FLAGS_frames > 0) s.drive.frames = FLAGS_frames;
  const auto start = std::chrono::steady_clock::now();
  ClassResult out{road_class, points_per_line, s.seed, SimulateWithMotion(s), {}};
  const Dataset& d = out.sim.dataset;

  if (d.checkerboard) out.runs.push_back(FromResult("opencv_static", SolveOpenCvStatic(d)));

  ClosedFormOptions cf;
  cf.reject_outliers = true;
  out.runs.push_back(FromResult("closed_form", SolveDataset(d, cf)));

  RefineOptions mount;
  mount.model = RefineModel::kMount;
  mount.loss = LossType::kCauchy;
  mount.covariance = false;
  const std::vector<double> temporal = TemporalSigma();
  // ISO 8608 classes double the road's amplitude from one to the next; so does the body motion
  // that the priors describe.
  const double scale = std::pow(2.0, road_class - 'C');
  for (int i = 0; i < 5; ++i) mount.temporal_sigma[i] = scale * temporal[i];
  mount.body_pitch_sigma *= scale;
  mount.body_roll_sigma *= scale;
  mount.body_heave_sigma *= scale;
  const Result mount_result = Refine(d, mount);
  if (!mount_result.mount) throw Error("the mount model returned no mount");
  out.runs.push_back(HeightFromRowRun(d, *mount_result.mount));

  RefineOptions per_frame;
  per_frame.loss = LossType::kCauchy;
  per_frame.covariance = false;
  out.runs.push_back(FromResult("refined_per_frame", Refine(d, per_frame)));
  out.runs.push_back(FromResult("refined_mount", mount_result));
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

// Error statistics of one method over the frames it solved.
struct MethodStats {
  std::string method;
  int solved = 0;
  ErrorStats pose[kPoseParameterCount];  // per pose parameter (Index)
  ErrorStats ground[3];                  // at kGroundDistances
};

MethodStats Stats(const Dataset& d, const MethodRun& run) {
  MethodStats out;
  out.method = run.method;
  std::vector<double> values[kPoseParameterCount], ground[3];
  for (std::size_t i = 0; i < d.frames.size(); ++i) {
    if (!run.poses[i]) continue;
    ++out.solved;
    const GroundPose& truth = *d.frames[i].truth;
    const PoseError e = PoseDifference(*run.poses[i], truth);
    for (const PoseParameter p : kAllPoseParameters) values[Index(p)].push_back(Get(e, p));
    for (int k = 0; k < 3; ++k) {
      GroundPointOptions gp;
      gp.count = 1;
      gp.x_near = kGroundDistances[k];
      const auto points = GroundPointErrors(d.camera.K(), truth, *run.poses[i], d.camera_x, gp);
      if (points.size() == 1 && points[0].ok) ground[k].push_back(points[0].error);
    }
  }
  for (int p = 0; p < kPoseParameterCount; ++p) out.pose[p] = ComputeStats(values[p]);
  for (int k = 0; k < 3; ++k) out.ground[k] = ComputeStats(ground[k]);
  return out;
}

std::string GroundName(int k) { return "ground@" + Significant(kGroundDistances[k], 3) + "m"; }

void Write(const std::vector<ClassResult>& classes) {
  const std::string out = FLAGS_out;
  {
    CsvFile csv(out + "/undulating_road_series.csv",
                {"road_class", "frame", "time_s", "method", "yaw_deg", "pitch_deg", "roll_deg",
                 "height_m", "lateral_m"});
    for (const ClassResult& c : classes) {
      if (c.points_per_line != classes.back().points_per_line) continue;
      const Dataset& d = c.sim.dataset;
      for (std::size_t i = 0; i < d.frames.size(); ++i) {
        const auto row = [&](const std::string& method, const GroundPose& p) {
          csv << std::string(1, c.road_class) << d.frames[i].id << d.frames[i].time.value_or(0.0)
              << method << p.yaw << p.pitch << p.roll << p.height << p.lateral;
          csv.EndRow();
        };
        row("truth", *d.frames[i].truth);
        for (const MethodRun& r : c.runs) {
          if (r.poses[i]) row(r.method, *r.poses[i]);
        }
      }
    }
    csv.Close();
  }
  std::vector<std::vector<MethodStats>> stats;
  {
    CsvFile csv(out + "/undulating_road.csv",
                {"road_class", "points_per_line", "method", "parameter", "unit", "frames", "mean",
                 "rms", "median", "p95", "max"});
    for (const ClassResult& c : classes) {
      stats.emplace_back();
      for (const MethodRun& r : c.runs) {
        const MethodStats s = Stats(c.sim.dataset, r);
        stats.back().push_back(s);
        const auto row = [&](const std::string& parameter, const char* unit, const ErrorStats& e) {
          csv << std::string(1, c.road_class) << c.points_per_line << r.method << parameter << unit
              << e.count << e.mean << e.rms << e.median << e.p95 << e.max;
          csv.EndRow();
        };
        for (const PoseParameter p : kAllPoseParameters) {
          row(PoseParameterName(p), PoseParameterUnit(p), s.pose[Index(p)]);
        }
        for (int k = 0; k < 3; ++k) row(GroundName(k), "m", s.ground[k]);
      }
    }
    csv.Close();
  }

  std::ostringstream md;
  md << "## Undulating road\n\n"
     << "`undulating_road --classes " << FLAGS_classes << " --points_per_line "
     << FLAGS_points_per_line << " --frames " << classes.front().sim.dataset.frames.size()
     << " --seed " << classes.front().seed << " --row_distance " << FLAGS_row_distance
     << " --temporal_sigma " << FLAGS_temporal_sigma
     << (FLAGS_scenario.empty() ? "" : " --scenario " + FLAGS_scenario) << "`: "
     << (FLAGS_scenario.empty()
             ? "the `undulating_road` scenario (a car at 10 m/s, a 1280x720 camera with "
               "distortion 1.3 m up, lane lines 3.5 m apart, points from 5 to 30 m ahead, 0.5 px "
               "noise, 2 % outliers of 20-50 px, 1 cm offset errors)"
             : "the scenario")
     << ", driven over ISO 8608 roads of each class with the same seed. RMS errors against the "
        "per-frame truth: angles in degrees, lengths in millimetres; ground@d: back-projection "
        "error of the ground point d m ahead of the camera on the line Y = 0 of the road, the "
        "middle of the vehicle's lane.\n\n";
  for (std::size_t c = 0; c < classes.size(); ++c) {
    const Dataset& d = classes[c].sim.dataset;
    std::vector<double> h, pitch, roll;
    for (const Frame& f : d.frames) {
      h.push_back(f.truth->height);
      pitch.push_back(f.truth->pitch);
      roll.push_back(f.truth->roll);
    }
    const auto spread = [](std::vector<double> v) {
      double mean = 0.0;
      for (double x : v) mean += x / v.size();
      for (double& x : v) x -= mean;
      return ComputeStats(v).rms;
    };
    md << "### Class " << classes[c].road_class << ", " << classes[c].points_per_line
       << " points per line (" << d.frames.size() << " frames, " << Fixed(classes[c].seconds, 1)
       << " s for all methods)\n\n"
       << "The truth moves by (standard deviation over the drive) height "
       << Fixed(1000.0 * spread(h), 1) << " mm, pitch " << Fixed(spread(pitch), 3) << " deg, roll "
       << Fixed(spread(roll), 3) << " deg.\n\n";
    MarkdownTable table({"method", "frames", "yaw", "pitch", "roll", "height (mm)", "lateral (mm)",
                         "ground@5m (mm)", "ground@10m (mm)", "ground@20m (mm)"});
    for (const MethodStats& s : stats[c]) {
      std::vector<std::string> row = {s.method, std::to_string(s.solved)};
      for (const PoseParameter p : kAllPoseParameters) {
        const double rms = s.pose[Index(p)].rms;
        row.push_back(IsAngle(p) ? Fixed(rms, 4) : Fixed(1000.0 * rms, 2));  // deg, mm
      }
      for (int k = 0; k < 3; ++k) row.push_back(Fixed(1000.0 * s.ground[k].rms, 1));
      table.AddRow(row);
    }
    md << table.str() << '\n';

    // The issue's targets: per-frame height RMS >= 3x (class C) / 6x (class D) lower than the
    // static calibration's; ground error at 20 m >= 5x lower on class C.
    const MethodStats* st = nullptr;
    for (const MethodStats& s : stats[c]) {
      if (s.method == "opencv_static") st = &s;
    }
    const char rc = classes[c].road_class;
    if (st && (rc == 'C' || rc == 'D')) {
      const double need_h = rc == 'C' ? 3.0 : 6.0;
      md << "**Targets, class " << rc << ":** per-frame height RMS at least " << need_h
         << "× lower than opencv_static's"
         << (rc == 'C' ? ", and the ground-point error at 20 m at least 5× lower" : "") << ".\n\n";
      MarkdownTable t({"method", "static / method, height RMS", "met",
                       "static / method, ground@20m RMS", "met"});
      for (const MethodStats& s : stats[c]) {
        if (&s == st) continue;
        const double rh = st->pose[kHeight].rms / s.pose[kHeight].rms;
        const double rg = st->ground[2].rms / s.ground[2].rms;
        t.AddRow({s.method, Fixed(rh, 2), rh >= need_h ? "yes" : "**no**", Fixed(rg, 2),
                  rc == 'C' ? (rg >= 5.0 ? "yes" : "**no**") : "(no target)"});
      }
      md << t.str() << '\n';
    }
    md << "height_from_row holds the angles at their calibrated values, so every change of the "
          "body's pitch moves the row's rays: its height error is about the row's distance times "
          "the pitch change (here "
       << Significant(FLAGS_row_distance, 3) << " m × " << Fixed(spread(pitch), 3)
       << "° = " << Fixed(1000.0 * FLAGS_row_distance * spread(pitch) * kDegToRad, 1)
       << " mm RMS). The paper's compensation assumes a body that heaves without pitching.";
    for (const MethodStats& s : stats[c]) {
      if (s.method != "height_from_row" || !st) continue;
      md << " Here its height RMS is " << Fixed(1000.0 * s.pose[kHeight].rms, 1)
         << " mm, against opencv_static's " << Fixed(1000.0 * st->pose[kHeight].rms, 1) << " mm"
         << (s.pose[kHeight].rms > st->pose[kHeight].rms ? ": worse than no compensation" : "")
         << '.';
    }
    md << " The per-frame methods re-estimate the angles in every frame.\n\n";
    if (classes[c].points_per_line == classes.back().points_per_line) {
      md << "Figure: `undulating_road_" << rc << ".png`, height, pitch and roll against time, "
         << "every method and the truth (" << classes[c].points_per_line
         << " points per line).\n\n";
    }
  }
  WriteText(out + "/undulating_road.md", md.str());
}

int Run() {
  MakeOutputFolder(FLAGS_out);
  if (!(FLAGS_row_distance > 0.0)) throw InputError("--row_distance: must be > 0");
  const std::string path = FLAGS_scenario.empty()
                               ? SourcePath("datasets/scenarios/undulating_road.json")
                               : FLAGS_scenario;
  const Scenario scenario = ReadScenarioFile(path);
  std::vector<int> densities;
  for (double n : ParseNumberList(FLAGS_points_per_line, "--points_per_line")) {
    if (!(n >= 2 && n == std::floor(n))) {
      throw InputError("--points_per_line: must be whole numbers >= 2");
    }
    densities.push_back(static_cast<int>(n));
  }
  std::vector<char> road_classes;
  for (const std::string& c : ParseNameList(FLAGS_classes)) {
    if (c.size() != 1 || c[0] < 'A' || c[0] > 'H') {
      throw InputError("--classes: '" + c + "' is not an ISO 8608 class A..H");
    }
    road_classes.push_back(c[0]);
  }
  if (road_classes.empty()) throw InputError("--classes: name at least one class");
  if (FLAGS_frames < 0) throw InputError("--frames: must be >= 0 (0: the scenario's)");
  TemporalSigma();
  std::vector<ClassResult> classes;
  for (int n : densities) {
    for (char c : road_classes) {
      classes.push_back(RunClass(scenario, c, n));
      LOG(INFO) << "class " << c << ", " << n << " points per line: " << classes.back().seconds
                << " s";
    }
  }
  Write(classes);
  std::cout << "undulating_road: wrote " << FLAGS_out << "/undulating_road.{csv,md} and "
            << "undulating_road_series.csv\n";
  return 0;
}

}  // namespace
}  // namespace groundcal::bench

int main(int argc, char** argv) {
  return groundcal::bench::BenchMain(
      argc, argv, "undulating_road",
      "undulating_road --out DIR [--classes C,D] [--points_per_line 10,20] [--frames N] [--seed S] "
      "[--row_distance M] [--temporal_sigma Y,P,R,H,L] [--scenario FILE]",
      &groundcal::bench::Run);
}
