// The image layer's detector (groundcal detect): the ground markings of a target found in an
// image, as the lines of a dataset frame. Part of the image layer (src/image/, OpenCV imgproc and
// calib3d private).
//
// A painted marking of width w > 0 at offset o shows two edges, at o - w/2 and o + w/2 of its
// set: under perspective the midpoint of the two edges in an image row is not the image of the
// centre line, so each edge is a line of the dataset in its own right (DetectionLineSets). Where
// a marking is narrow in the whole image (its edges less than 4 px apart: far tape), its centre
// o is measured instead, as the ridge of the grey level, where the midpoint's bias is far below
// 0.01 px; so a marking is three lines of the dataset, of which a frame has the edges or the
// centre. An `edge` line (a curb, the asphalt's border) and a thin line (w = 0: a tile joint)
// are one line at o; a thin line is measured as the ridge of the grey level (found as a narrow
// pair of opposite edges, or as one edge where the image does not resolve it). A chessboard
// gives its rows and its columns as two sets (ChessboardLineSets).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "groundcal/camera.h"
#include "groundcal/dataset.h"
#include "groundcal/pose.h"
#include "groundcal/target.h"

namespace cv {
class Mat;
}

namespace groundcal {

// Which edge of a target's line a dataset line is.
enum class EdgeSide {
  kLower = -1,  // the marking's edge at offset - width / 2
  kLine = 0,    // the line itself: an edge, a thin line, a marking's centre, a board's row
  kUpper = 1,   // the marking's edge at offset + width / 2
};

struct DetectionLine {
  std::size_t target_line = 0;  // index in the target set's offsets (a chessboard's row/column)
  EdgeSide side = EdgeSide::kLine;
  ResolvedLine kind;  // the target line's marking, width and dashes
};

struct DetectionLineSet {
  // The dataset's set: the target set's name, direction and offset_sigma; one offset per
  // detection line, in the order of `lines` (target lines in order; a marking's lower edge,
  // its centre, its upper edge).
  LineSet set;
  std::vector<DetectionLine> lines;
};

// The dataset line sets of a target (for a chessboard, ChessboardLineSets with every line
// kLine). Throws InputError "<source>: line_sets[1]: ..." when two edges of a set fall within
// kMinOffsetSeparation of each other (markings that touch or overlap).
std::vector<DetectionLineSet> DetectionLineSets(const Target& target,
                                                const std::string& source = "<target>");

struct DetectOptions {
  // Edge points: the least gradient across an edge, grey levels per pixel (8-bit scale).
  double min_gradient = 6.0;
  // A point farther than this from its line's consensus fit is an outlier (undistorted px).
  double outlier_px = 1.5;
  // Straightness: a frame is refused when a line's inliers lie farther than this from their
  // fitted line (RMS, undistorted pixels): a curve, a lane change.
  double max_line_rms_px = 1.0;
  // Fewer inlier points than this and a line is not used.
  int min_points_per_line = 12;
  // A frame whose lines the closed form cannot put on one pose within this RMS (pixels) is
  // refused: some line is associated with the wrong offset (or is no marking at all).
  double max_frame_rms_px = 1.0;
  // With a mount_guess, a frame whose closed form turns the camera more than this from the
  // guess (yaw, pitch or roll), or puts it higher or lower by more than this factor, is refused:
  // three lines always fit some pose, and lines through the vanishing point that are no
  // markings (rails, a fence's base) make one that is far off.
  double max_guess_angle_deg = 20.0;
  double max_guess_height_ratio = 1.5;
  // Sequence: a frame whose vanishing point lies more than this many robust sigmas (1.4826 x
  // the median absolute deviation, at least 0.1 deg) from the sequence's median is refused.
  double vanishing_band_sigmas = 6.0;
};

// What the detector saw in one image, for --debug-dir and for the pictures of calibrate.
struct DetectedSegment {
  Eigen::Vector2d a = Eigen::Vector2d::Zero();  // raw pixels
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  int set = -1;   // index in the detection line sets, -1: no set's vanishing point
  int line = -1;  // index of the detection line in that set, -1: not associated
};

struct FrameDetection {
  // id, image (the caller's), lines (raw pixels, outliers dropped) and, where the frame cannot
  // be used, `rejected` with the reason.
  Frame frame;
  std::vector<DetectedSegment> segments;
  // Per detection line set: the vanishing point as a unit ray in the camera frame (undistorted,
  // K^-1 applied, z >= 0), where the frame has it: in a frame that is used, the ray of the set's
  // direction under the closed-form pose (all lines fitted at once), else the least-squares
  // point of the set's lines.
  std::vector<std::optional<Eigen::Vector3d>> vanishing_rays;
  // The closed form of the frame's lines (SolveFrame), where the frame is used: the prior for
  // the next frame, and the check that the lines agree on one pose.
  std::optional<GroundPose> closed_form;
  double closed_form_rms_px = 0.0;
  // Found by Detector::DetectNear's band search (no segments: no vanishing point was searched
  // for), not by a search of the whole image.
  bool band_search = false;
};

class Detector {
 public:
  // Checks the target (Target::Check) and the camera (CameraIntrinsics::Check).
  Detector(const CameraIntrinsics& camera, const Target& target, DetectOptions options = {});

  // The markings in `image`: 8- or 16-bit, 1, 3 or 4 channels (colour as BGR, as cv::imread
  // gives it), of the camera's size (InputError "<what>: the image is WxH, the camera's WxH"
  // otherwise). `prior` (the previous frame's pose, or the target's mount_guess when absent)
  // narrows the search; for a chessboard, its yaw chooses the corner of the board's origin (the
  // board's symmetry: the labelling whose closed-form yaw is nearest it; without either, the
  // board's x up the image). A frame in which the target is not found is returned with
  // `rejected`.
  FrameDetection Detect(const cv::Mat& image, const std::string& id,
                        const std::optional<GroundPose>& prior = std::nullopt) const;

  // The markings in the next image of a sequence, searched for near `previous` (this detector's
  // detection of an earlier frame): each of its lines only in a band of 12 px around where its
  // closed form puts it, without the segments, vanishing points and association of Detect, and
  // measured at sub-pixel as Detect measures them; the frame then passes Detect's checks. Where
  // a line of `previous` is not found, or is not straight, or the lines do not agree on one pose
  // within DetectOptions::max_frame_rms_px: Detect(image, id, previous.closed_form), as also when
  // `previous` was refused or the target is a chessboard. Lines that `previous` lacked are not
  // looked for: a caller searches the whole image now and then (SequenceDetector) to find lines
  // that come into view.
  FrameDetection DetectNear(const cv::Mat& image, const std::string& id,
                            const FrameDetection& previous) const;

  const std::vector<DetectionLineSet>& line_sets() const { return line_sets_; }
  bool IsChessboard() const { return target_.chessboard.has_value(); }
  const Target& target() const { return target_; }
  // A dataset with the camera, the target's camera_position.x and the detection line sets; no
  // frames.
  Dataset DatasetHeader() const;

 private:
  // The image's size checked and the image made 8-bit grey.
  cv::Mat Grey(const cv::Mat& image, const std::string& id) const;
  // The checks of a detection's lines against one pose (closed form RMS, the mount guess): the
  // closed form and the vanishing rays set, or `rejected`. Returns false when the frame needed
  // a line dropped (WithoutOneTargetLine) or was refused.
  bool SolveAndCheck(FrameDetection& detection) const;
  // The target's roi on a frame's lines under `pose`: the points whose ground point is not
  // within roi.near..far ahead of the camera (along X) left out, and the lines left with fewer
  // than DetectOptions::min_points_per_line. True when a point was left out.
  bool WithinRoi(const GroundFromCamera& pose, Frame* frame) const;
  // The reason a frame's pose is refused against the target's mount_guess (more than
  // DetectOptions::max_guess_angle_deg or max_guess_height_ratio off), or nullopt.
  std::optional<std::string> FarFromTheMountGuess(const GroundPose& pose) const;
  // A chessboard's frame relabelled at the corner (internal::ChessboardTurns: the board's
  // symmetry) whose closed-form yaw is nearest `yaw` (deg, on the circle); as it is when no
  // labelling solves.
  void TurnChessboardTowards(double yaw, Frame* frame) const;

  CameraIntrinsics camera_;
  Target target_;
  DetectOptions options_;
  std::vector<DetectionLineSet> line_sets_;
};

// The frames of a sequence in order, as `groundcal detect` searches them: a chessboard in the
// whole image of each, its origin at the corner nearest the mount guess's yaw or else the
// circular mean of the yaws of the frames before (the first: the board's x up the image), so
// that the frames' poses and their median are of one corner; lines each near the last
// frame used (Detector::DetectNear), the whole image every `whole_image_every`-th frame (lines
// that come into view, an obstacle passed, are found again there) and where the band search
// fails; a frame refused with the last frame's pose as the prior is searched again without it (a
// jump between photographs).
class SequenceDetector {
 public:
  static constexpr int kWholeImageEvery = 10;
  explicit SequenceDetector(const Detector& detector, int whole_image_every = kWholeImageEvery);
  FrameDetection Next(const cv::Mat& image, const std::string& id);

 private:
  const Detector& detector_;
  int whole_image_every_;
  std::optional<FrameDetection> last_used_;  // without its segments
  int in_bands_ = 0;                         // frames searched in bands since the whole image
  std::vector<double> board_yaws_;           // a chessboard's: the used frames' closed-form yaw
};

// Frame selection over a sequence: a frame not yet refused whose vanishing point of a set lies
// outside the robust band around the sequence's median (DetectOptions::vanishing_band_sigmas) gets
// `rejected` with both angles. Needs three frames with the set; fewer: nothing refused.
void SelectFrames(std::vector<FrameDetection>& frames, const DetectOptions& options = {});

// A frame's buffers (the gradients', Canny's: tens of MB) are, by glibc's defaults, mapped and
// unmapped at every frame and their pages faulted in afresh, which took three times the
// whole-image search's own time. This keeps freed memory in the process for the next
// frame (mallopt: trim threshold 256 MB, mmap threshold 32 MB, top pad 64 MB; a few MB more
// resident). Process-wide, so the caller's choice: `groundcal detect` makes it at start.
// Does nothing without glibc.
void KeepFrameBuffersAllocated();

// `image` as 8-bit grey: colour (3 channels BGR, 4 BGRA: the alpha is ignored) to grey with
// OpenCV's weights, 16-bit scaled by 1/257. Throws InputError "<what>: ..." for another depth
// or channel count.
cv::Mat ToGrey8(const cv::Mat& image, const std::string& what = "<image>");

}  // namespace groundcal
