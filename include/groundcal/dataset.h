// The dataset: camera, line sets, frames of observations (dataset-format.md).
#pragma once

#include <Eigen/Core>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/pose.h"

namespace groundcal {

// A family of parallel ground lines: direction u = (cos a, sin a, 0), offsets along
// w = (-sin a, cos a, 0). For a = 0 the offsets are the lines' Y.
struct LineSet {
  std::string name;             // unique within the dataset
  double direction_deg = 0.0;   // a, from X towards Y
  std::vector<double> offsets;  // signed, distinct, >= 2
  double offset_sigma = 0.0;    // 1 sigma of the measured offsets, m (0: exact)

  Eigen::Vector3d Direction() const;  // u
  Eigen::Vector3d Normal() const;     // w
};

// Raw pixels observed on one line of a set.
struct LineObservation {
  std::string set;
  int index = 0;                        // which offset of the set
  std::vector<Eigen::Vector2d> points;  // raw (distorted) pixels, in the order given
};

struct VanishingPointObservation {
  std::string set;
  Eigen::Vector2d point = Eigen::Vector2d::Zero();  // raw pixel
};

// A marker with a known ground position and its raw pixel.
struct GroundPointObservation {
  Eigen::Vector2d ground = Eigen::Vector2d::Zero();  // (X, Y) in G, m
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();   // raw pixel
};

struct Frame {
  std::string id;
  std::optional<double> time;  // s, non-decreasing over the frames
  std::vector<LineObservation> lines;
  std::vector<VanishingPointObservation> vanishing_points;
  std::optional<double> lateral;  // known lateral position b in this frame, m
  std::vector<GroundPointObservation> ground_points;
  std::optional<GroundPose> truth;
};

// Views of a checkerboard lying on the ground, for the OpenCV static-calibration baseline.
struct Checkerboard {
  int columns = 0;      // inner corners per row
  int rows = 0;         // inner corners per column
  double square = 0.0;  // m
  int reference_view = 0;
  Eigen::Vector2d board_origin_on_ground = Eigen::Vector2d::Zero();
  std::vector<std::vector<Eigen::Vector2d>> views;  // raw corners, OpenCV's row-major order
};

struct Dataset {
  CameraIntrinsics camera;
  double camera_x = 0.0;  // camera_position.x: the longitudinal position l, m
  std::vector<LineSet> line_sets;
  std::vector<Frame> frames;
  std::optional<Checkerboard> checkerboard;

  // The set with that name, or nullptr.
  const LineSet* FindLineSet(const std::string& name) const;
};

// Readers check everything dataset-format.md says and throw InputError with the JSON path of
// the first problem (`frames[3].lines[1].points[7]: ...`). `source` names the input in messages.
Dataset ReadDataset(std::istream& in, const std::string& source = "<stream>");
Dataset ReadDatasetFile(const std::string& path);

// Writers use full precision, so that a file read back gives the same numbers bit for bit.
void WriteDataset(const Dataset& dataset, std::ostream& out);
void WriteDatasetFile(const Dataset& dataset, const std::string& path);

}  // namespace groundcal
