// The dataset line sets of a target (a marking's two edges as two lines) and the conversion of
// any decoded image to 8-bit grey.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "groundcal/detect.h"
#include "groundcal/error.h"

namespace groundcal {

std::vector<DetectionLineSet> DetectionLineSets(const Target& target, const std::string& source) {
  std::vector<DetectionLineSet> sets;
  if (target.chessboard) {
    for (const LineSet& board_set : ChessboardLineSets(*target.chessboard)) {
      DetectionLineSet set;
      set.set = board_set;
      for (std::size_t k = 0; k < board_set.offsets.size(); ++k) {
        DetectionLine line;
        line.target_line = k;
        line.side = EdgeSide::kLine;
        set.lines.push_back(line);
      }
      sets.push_back(set);
    }
    return sets;
  }
  for (std::size_t s = 0; s < target.line_sets.size(); ++s) {
    const TargetLineSet& target_set = target.line_sets[s];
    DetectionLineSet set;
    set.set = target_set.set;
    set.set.offsets.clear();
    for (std::size_t k = 0; k < target_set.set.offsets.size(); ++k) {
      const ResolvedLine kind = target_set.Line(k);
      const double offset = target_set.set.offsets[k];
      DetectionLine line;
      line.target_line = k;
      line.kind = kind;
      if (kind.marking == Marking::kEdge || kind.marking_width <= 0.0) {
        line.side = EdgeSide::kLine;
        set.lines.push_back(line);
        set.set.offsets.push_back(offset);
        continue;
      }
      // One painted marking: its edges and centre are off together, its width is exact.
      std::vector<int> group;
      for (const EdgeSide side : {EdgeSide::kLower, EdgeSide::kLine, EdgeSide::kUpper}) {
        line.side = side;
        set.lines.push_back(line);
        group.push_back(static_cast<int>(set.set.offsets.size()));
        set.set.offsets.push_back(offset + static_cast<int>(side) * kind.marking_width / 2.0);
      }
      set.set.offset_groups.push_back(group);
    }
    try {
      set.set.Check(source, "line_sets[" + std::to_string(s) + "]");
    } catch (const InputError& e) {
      throw InputError(std::string(e.what()) +
                       " (the markings' edges, at offset +- marking_width / 2: markings that "
                       "touch or overlap cannot be told apart)");
    }
    sets.push_back(set);
  }
  return sets;
}

cv::Mat ToGrey8(const cv::Mat& image, const std::string& what) {
  if (image.empty()) throw InputError(what + ": the image is empty");
  if (image.dims != 2) throw InputError(what + ": not a 2-D image");
  const int channels = image.channels();
  if (channels != 1 && channels != 3 && channels != 4) {
    throw InputError(what + ": an image of " + std::to_string(channels) +
                     " channels (1, 3 or 4 are read)");
  }
  cv::Mat eight;
  switch (image.depth()) {
    case CV_8U:
      eight = image;
      break;
    case CV_16U:
      image.convertTo(eight, CV_8U, 1.0 / 257.0);
      break;
    default:
      throw InputError(what + ": an image of " + std::to_string(image.elemSize1() * 8) +
                       "-bit samples that are not unsigned 8 or 16 bits");
  }
  if (channels == 1) return eight.isContinuous() ? eight : eight.clone();
  cv::Mat grey;
  cv::cvtColor(eight, grey, channels == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  return grey;
}

}  // namespace groundcal
