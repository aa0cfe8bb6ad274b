// Writes the seed corpus of every harness (fuzz/README.md), from the shipped files:
//
//   groundcal_fuzz_seeds SOURCE_DIR OUT_DIR
//
//   OUT_DIR/dataset/   small datasets (1-3 frames) cut from datasets/examples/, the scenarios
//                      simulated in every situation (a-e, 2 frames, few points), with and
//                      without a checkerboard; tests/data/good/ and tests/data/bad/
//   OUT_DIR/solve/     the same small datasets (no checkerboard), each with a few solver
//                      configurations (`x-fuzz-config`, solve_config.h)
//   OUT_DIR/track/     the same small datasets (no checkerboard), and each as track --stdin's
//                      lines (a header line, a frame per line; one with a line it skips)
//   OUT_DIR/result/    the results of solve and refine (per_frame, mount) on them
//   OUT_DIR/scenario/  datasets/scenarios/
//   OUT_DIR/camera/    OpenCV camera files: opencv-doc's and ones written here with
//                      cv::FileStorage as YAML, XML and JSON, with 0-14 distortion numbers;
//                      tests/data/cameras/ (ROS camera_info, JSON camera objects, bad ones)
//   OUT_DIR/target/    target files: tests/data/fuzz/target/, tests/data/bad-targets/ and a
//                      few written with WriteTarget (line sets with overrides, a chessboard)
//   OUT_DIR/image/     small images written by OpenCV: PNG (8- and 16-bit; grey, BGR, BGRA),
//                      JPEG (grey, colour), BMP, TIFF, PGM, PPM; a JPEG and a PNG cut short
//
// Everything is made by the library's own writers, so that the seeds are valid files.
#include <glog/logging.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "groundcal/simulator.h"
#include "groundcal/target.h"
#include "solve_config.h"

namespace {

namespace fs = std::filesystem;
using namespace groundcal;

fs::path out_dir;

void WriteSeed(const std::string& harness, const std::string& name, const std::string& text) {
  const fs::path folder = out_dir / harness;
  fs::create_directories(folder);
  std::ofstream(folder / name, std::ios::binary) << text;
}

void CopySeeds(const std::string& harness, const fs::path& from, const std::string& extension) {
  if (!fs::is_directory(from)) return;
  for (const auto& entry : fs::directory_iterator(from)) {
    if (entry.path().extension() == extension) {
      fs::create_directories(out_dir / harness);
      fs::copy_file(entry.path(), out_dir / harness / entry.path().filename(),
                    fs::copy_options::overwrite_existing);
    }
  }
}

std::string DatasetText(const Dataset& dataset) {
  std::ostringstream text;
  WriteDataset(dataset, text);
  return text.str();
}

// The dataset with the configuration key first (the reader ignores `x-` keys).
std::string WithConfig(const std::string& dataset_text, unsigned config) {
  return "{\"x-fuzz-config\": " + std::to_string(config) + "," + dataset_text.substr(1);
}

Dataset FirstFrames(const Dataset& full, std::size_t frames, int board_views) {
  Dataset small = full;
  small.frames.resize(std::min(frames, full.frames.size()));
  if (small.checkerboard) {
    if (board_views == 0) {
      small.checkerboard.reset();
    } else {
      small.checkerboard->views.resize(
          std::min<std::size_t>(board_views, small.checkerboard->views.size()));
      small.checkerboard->reference_view = 0;
    }
  }
  return small;
}

// A few points per line: the seeds stay small and fast.
void ThinLines(Dataset* dataset, std::size_t points) {
  for (Frame& frame : dataset->frames) {
    for (LineObservation& line : frame.lines) {
      if (line.points.size() <= points) continue;
      std::vector<Eigen::Vector2d> kept;
      for (std::size_t k = 0; k < points; ++k) {
        kept.push_back(line.points[k * (line.points.size() - 1) / (points - 1)]);
      }
      line.points = kept;
    }
  }
}

// The solver configurations each solve seed is written with.
constexpr unsigned kSeedConfigs[] = {
    0,                                                           // per_frame, no covariance
    fuzz::kCovariance,                                           // per_frame, covariance
    fuzz::kMount | fuzz::kCovariance,                            // mount, covariance
    fuzz::kMount | (2u << fuzz::kLossShift) | fuzz::kRigidBody,  // mount, cauchy, rigid body
    fuzz::kEstimateOffsets | fuzz::kFreeIntrinsics | fuzz::kTemporal | fuzz::kCovariance,
};

// The dataset as track --stdin reads it: the header on one line, then a frame per line.
std::string JsonLines(const std::string& dataset_text) {
  nlohmann::json document = nlohmann::json::parse(dataset_text);
  const nlohmann::json frames = document["frames"];
  document.erase("frames");
  std::string lines = document.dump() + "\n";
  for (const nlohmann::json& frame : frames) lines += frame.dump() + "\n";
  return lines;
}

void AddSmallDataset(const std::string& name, const Dataset& dataset) {
  WriteSeed("dataset", name + ".json", DatasetText(dataset));
  Dataset plain = dataset;
  plain.checkerboard.reset();
  const std::string text = DatasetText(plain);
  WriteSeed("track", name + ".json", text);
  const std::string lines = JsonLines(text);
  WriteSeed("track", name + ".jsonl", lines);
  WriteSeed("track", name + "-skipped.jsonl",
            lines.substr(0, lines.find('\n') + 1) + "{\"id\": 3}\n\n" +
                lines.substr(lines.find('\n') + 1));
  for (const unsigned config : kSeedConfigs) {
    WriteSeed("solve", name + "-config" + std::to_string(config) + ".json",
              WithConfig(text, config));
  }
  // Results of the solvers on it: the result harness's seeds.
  try {
    std::ostringstream solved;
    WriteResult(SolveDataset(plain, {}, name), solved);
    WriteSeed("result", name + "-closed_form.json", solved.str());
    for (const unsigned config : {unsigned{fuzz::kCovariance}, fuzz::kMount | fuzz::kCovariance}) {
      std::ostringstream refined;
      WriteResult(Refine(plain, fuzz::MakeSolveConfig(config).refine, name), refined);
      WriteSeed("result", name + "-refined" + std::to_string(config) + ".json", refined.str());
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "groundcal_fuzz_seeds: %s: no result seed: %s\n", name.c_str(), e.what());
  }
}

void CameraSeeds(const fs::path& opencv_data) {
  for (const char* file : {"left_intrinsics.yml", "intrinsics.yml", "calibration.yml"}) {
    if (fs::exists(opencv_data / file)) {
      fs::create_directories(out_dir / "camera");
      fs::copy_file(opencv_data / file, out_dir / "camera" / file,
                    fs::copy_options::overwrite_existing);
    }
  }
  const cv::Mat k = (cv::Mat_<double>(3, 3) << 480, 0, 320, 0, 480, 240, 0, 0, 1);
  for (const int n : {0, 4, 5, 8, 12, 14}) {
    cv::Mat d(1, n, CV_64F);
    for (int c = 0; c < n; ++c) d.at<double>(0, c) = 0.01 * (c + 1) * (c % 2 == 0 ? 1 : -1);
    for (const char* extension : {".yml", ".xml", ".json"}) {
      fs::create_directories(out_dir / "camera");
      const fs::path path = out_dir / "camera" / ("written-" + std::to_string(n) + extension);
      cv::FileStorage fs(path.string(), cv::FileStorage::WRITE);
      fs << "image_width" << 640 << "image_height" << 480 << "camera_matrix" << k;
      if (n > 0) fs << "distortion_coefficients" << d;
      fs.release();
    }
  }
}

// Targets written by WriteTarget: every key of the format once, and a chessboard.
void TargetSeeds() {
  Target target;
  TargetLineSet lanes;
  lanes.set.name = "lanes";
  lanes.set.offsets = {-5.25, -1.75, 1.75, 5.25};
  lanes.set.offset_sigma = 0.01;
  lanes.marking_width = 0.15;
  lanes.lines.resize(4);
  lanes.lines[0].marking = Marking::kEdge;
  lanes.lines[1].dashed = true;
  lanes.lines[2].marking_width = 0.12;
  lanes.lines[3].marking = Marking::kDark;
  target.line_sets.push_back(lanes);
  TargetLineSet joints;
  joints.set.name = "joints";
  joints.set.direction_deg = 90.0;
  joints.set.offsets = {0.0, 0.6, 1.2};
  joints.marking = Marking::kDark;
  target.line_sets.push_back(joints);
  target.camera_x = 0.5;
  target.mount_guess = GroundPose{0.0, -5.0, 0.0, 1.3, 0.0, 0.2};
  target.roi = GroundRoi{3.0, 40.0};
  std::ostringstream text;
  WriteTarget(target, text);
  WriteSeed("target", "written-line-sets.json", text.str());
  Target board;
  board.chessboard = TargetChessboard{9, 6, 0.025};
  std::ostringstream board_text;
  WriteTarget(board, board_text);
  WriteSeed("target", "written-chessboard.json", board_text.str());
}

// Small images in every format the image harness tells apart, and two cut short.
void ImageSeeds() {
  cv::Mat grey(24, 32, CV_8UC1);
  cv::randu(grey, 0, 255);
  cv::Mat colour, alpha, deep;
  cv::cvtColor(grey, colour, cv::COLOR_GRAY2BGR);
  cv::cvtColor(grey, alpha, cv::COLOR_GRAY2BGRA);
  grey.convertTo(deep, CV_16U, 257.0);
  const struct {
    const char* name;
    const cv::Mat* image;
  } images[] = {{"grey.png", &grey},     {"colour.png", &colour}, {"alpha.png", &alpha},
                {"deep.png", &deep},     {"grey.jpg", &grey},     {"colour.jpg", &colour},
                {"colour.bmp", &colour}, {"grey.tif", &grey},     {"grey.pgm", &grey},
                {"colour.ppm", &colour}};
  for (const auto& image : images) {
    const std::string name = image.name;
    std::vector<unsigned char> bytes;
    if (!cv::imencode(name.substr(name.rfind('.')), *image.image, bytes)) continue;
    const std::string text(bytes.begin(), bytes.end());
    WriteSeed("image", name, text);
    if (name == "colour.jpg" || name == "grey.png")
      WriteSeed("image", "cut-" + name, text.substr(0, text.size() / 2));
  }
}

}  // namespace

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = google::GLOG_ERROR;
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s SOURCE_DIR OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path source = argv[1];
  out_dir = argv[2];
  try {
    for (const char* example : {"paper_track", "undulating_road", "floor_grid"}) {
      const Dataset full = ReadDatasetFile(
          (source / "datasets/examples" / (std::string(example) + ".json")).string());
      for (std::size_t frames = 1; frames <= 3; ++frames) {
        Dataset small = FirstFrames(full, frames, frames == 2 ? 2 : 0);
        if (frames == 3) ThinLines(&small, 4);
        AddSmallDataset(std::string(example) + "-" + std::to_string(frames), small);
      }
      Scenario scenario = ReadScenarioFile(
          (source / "datasets/scenarios" / (std::string(example) + ".json")).string());
      scenario.drive.frames = 2;
      scenario.checkerboard.reset();
      scenario.observation.points_per_line = 5;
      for (const Situation situation :
           {Situation::kA, Situation::kB, Situation::kC, Situation::kD, Situation::kE}) {
        Scenario s = scenario;
        s.observation.situation = situation;
        s.observation.lines.clear();
        s.observation.markers.clear();
        if (situation == Situation::kA || situation == Situation::kC) {
          s.observation.points_per_line = 2;
        }
        try {
          AddSmallDataset(std::string(example) + "-sim-" + SituationName(situation), Simulate(s));
        } catch (const Error& e) {
          std::fprintf(stderr, "groundcal_fuzz_seeds: %s in situation %s: %s\n", example,
                       SituationName(situation), e.what());
        }
      }
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "groundcal_fuzz_seeds: %s\n", e.what());
    return 1;
  }
  CopySeeds("dataset", source / "tests/data/good", ".json");
  CopySeeds("dataset", source / "tests/data/bad", ".json");
  CopySeeds("solve", source / "tests/data/good", ".json");
  CopySeeds("scenario", source / "datasets/scenarios", ".json");
  CameraSeeds("/usr/share/doc/opencv-doc/examples/data");
  for (const char* extension : {".yml", ".yaml", ".xml", ".json"}) {
    CopySeeds("camera", source / "tests/data/cameras", extension);
    CopySeeds("camera", source / "tests/data/cameras/bad", extension);
  }
  TargetSeeds();
  ImageSeeds();
  CopySeeds("target", source / "tests/data/fuzz/target", ".json");
  CopySeeds("target", source / "tests/data/bad-targets", ".json");
  for (const char* extension : {".yml", ".yaml", ".xml"}) {
    CopySeeds("camera", source / "tests/data/good", extension);
    CopySeeds("camera", source / "tests/data/bad", extension);
  }
  std::size_t count = 0;
  for (const auto& entry : fs::recursive_directory_iterator(out_dir)) {
    count += entry.is_regular_file() ? 1 : 0;
  }
  std::printf("groundcal_fuzz_seeds: %zu seeds in %s\n", count, out_dir.c_str());
  return 0;
}
