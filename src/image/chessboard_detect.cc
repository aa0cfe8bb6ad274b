// Chessboard mode: a board lying on the ground, its rows and columns as two line sets.
#include <Eigen/Core>
#include <Eigen/SVD>
#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "detect_internal.h"

namespace groundcal::internal {

std::optional<Eigen::Vector3d> VanishingRayOfLines(const Eigen::Matrix3d& K,
                                                   const std::vector<Eigen::Vector3d>& lines) {
  if (lines.size() < 2) return std::nullopt;
  // A pixel line l becomes K^T l on normalised coordinates; unit normals weigh every line alike.
  Eigen::MatrixXd A(lines.size(), 3);
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const Eigen::Vector3d n = K.transpose() * lines[k];
    const double scale = n.head<2>().norm();
    if (!(scale > 0.0)) return std::nullopt;
    A.row(static_cast<Eigen::Index>(k)) = (n / scale).transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  Eigen::Vector3d ray = svd.matrixV().col(2).normalized();
  if (ray.z() < 0.0) ray = -ray;
  return ray;
}

namespace {

using Grid = std::vector<std::vector<Eigen::Vector2d>>;  // [row][column], raw pixels

// The mean image step along the grid's columns (c + 1) and rows (r + 1).
Eigen::Vector2d ColumnStep(const Grid& g) {
  return (g.front().back() - g.front().front() + g.back().back() - g.back().front()) /
         (2.0 * static_cast<double>(g.front().size() - 1));
}
Eigen::Vector2d RowStep(const Grid& g) {
  return (g.back().front() - g.front().front() + g.back().back() - g.front().back()) /
         (2.0 * static_cast<double>(g.size() - 1));
}

Grid Reversed(const Grid& g, bool rows, bool columns) {
  Grid out = g;
  if (rows) std::reverse(out.begin(), out.end());
  if (columns)
    for (auto& row : out) std::reverse(row.begin(), row.end());
  return out;
}

Grid Transposed(const Grid& g) {
  Grid out(g.front().size(), std::vector<Eigen::Vector2d>(g.size()));
  for (std::size_t r = 0; r < g.size(); ++r)
    for (std::size_t c = 0; c < g[r].size(); ++c) out[c][r] = g[r][c];
  return out;
}

// The labellings of the corners that keep the board's handedness (the camera above it: the
// board's x step turned clockwise by a quarter in the image is its y step, cross > 0 with j
// down): `g` (its handedness made right) and the board turned by a half; a square pattern may
// also be turned by a quarter either way.
std::vector<Grid> Turns(Grid g) {
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
  };
  if (cross(ColumnStep(g), RowStep(g)) < 0.0) g = Reversed(g, true, false);
  std::vector<Grid> turns = {g, Reversed(g, true, true)};
  if (g.size() == g.front().size()) {
    // A quarter turn: transpose, then reverse the new columns (keeps the handedness).
    const Grid t = Reversed(Transposed(g), false, true);
    turns.push_back(t);
    turns.push_back(Reversed(t, true, true));
  }
  return turns;
}

// Of the turns, the one whose x step points most nearly up the image (board x along X, forward)
// and y step right (along -Y).
Grid Oriented(const Grid& g) {
  const std::vector<Grid> candidates = Turns(g);
  const Grid* best = nullptr;
  double best_score = -1e300;
  for (const Grid& c : candidates) {
    const Eigen::Vector2d x = ColumnStep(c).normalized(), y = RowStep(c).normalized();
    const double score = -x.y() + y.x();  // up the image, and to the right
    if (score > best_score) {
      best_score = score;
      best = &c;
    }
  }
  return *best;
}

// The frame's lines of a grid: set `rows` (index r: the corners of row r, along board x) and
// `columns` (index c).
std::vector<LineObservation> GridLines(const Grid& grid) {
  std::vector<LineObservation> lines;
  for (std::size_t r = 0; r < grid.size(); ++r) {
    LineObservation line;
    line.set = "rows";
    line.index = static_cast<int>(r);
    line.points = grid[r];
    lines.push_back(std::move(line));
  }
  for (std::size_t c = 0; c < grid.front().size(); ++c) {
    LineObservation line;
    line.set = "columns";
    line.index = static_cast<int>(c);
    for (const auto& row : grid) line.points.push_back(row[c]);
    lines.push_back(std::move(line));
  }
  return lines;
}

}  // namespace

FrameDetection DetectChessboard(const cv::Mat& grey, const TargetChessboard& board,
                                const std::string& id) {
  FrameDetection detection;
  detection.frame.id = id;
  const cv::Size pattern(board.columns, board.rows);
  std::vector<cv::Point2f> corners;
  bool found = cv::findChessboardCornersSB(grey, pattern, corners,
                                           cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
  if (!found) {
    found = cv::findChessboardCorners(grey, pattern, corners,
                                      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (found) {
      cv::cornerSubPix(grey, corners, cv::Size(11, 11), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-3));
    }
  }
  if (!found || corners.size() != static_cast<std::size_t>(board.columns) * board.rows) {
    detection.frame.rejected = "no chessboard of " + std::to_string(board.columns) + "x" +
                               std::to_string(board.rows) + " inner corners found";
    return detection;
  }
  // OpenCV's row-major order: corner r * columns + c.
  Grid grid(board.rows, std::vector<Eigen::Vector2d>(board.columns));
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c < board.columns; ++c) {
      const cv::Point2f& p = corners[static_cast<std::size_t>(r) * board.columns + c];
      grid[r][c] = Eigen::Vector2d(p.x, p.y);
    }
  detection.frame.lines = GridLines(Oriented(grid));
  return detection;
}

std::vector<Frame> ChessboardTurns(const Frame& frame, const TargetChessboard& board) {
  Grid grid(board.rows, std::vector<Eigen::Vector2d>(board.columns));
  std::size_t corners = 0;
  for (const LineObservation& line : frame.lines) {
    if (line.set != "rows" || line.index < 0 || line.index >= board.rows ||
        line.points.size() != static_cast<std::size_t>(board.columns))
      continue;
    grid[line.index] = line.points;
    corners += line.points.size();
  }
  if (corners != static_cast<std::size_t>(board.rows) * board.columns) return {frame};
  std::vector<Frame> turns;
  for (const Grid& g : Turns(grid)) {
    Frame turned = frame;
    turned.lines = GridLines(g);
    turns.push_back(std::move(turned));
  }
  return turns;
}

}  // namespace groundcal::internal
