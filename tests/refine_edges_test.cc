// The refinement at the edges of its input (issue 11): frames whose observations cannot
// constrain them, datasets of which no frame can be seeded.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "fixtures/worked_example.h"
#include "groundcal/refine.h"
#include "groundcal/result.h"
#include "test_util.h"

namespace groundcal {
namespace {

std::vector<double> Distances() {
  std::vector<double> d;
  for (int k = 0; k < 20; ++k) d.push_back(2.0 + 18.0 * k / 19.0);
  return d;
}

// The worked example's camera and lanes, `frames` frames of its pose with 0.3 px of noise.
Dataset LanesDataset(int frames, uint64_t seed) {
  Dataset d;
  d.camera = fixtures::WorkedExampleCamera();
  LineSet lanes;
  lanes.name = "lanes";
  lanes.offsets = fixtures::WorkedExampleOffsets();
  d.line_sets.push_back(lanes);
  std::mt19937_64 rng(seed);
  for (int i = 0; i < frames; ++i) {
    const LineSetView view =
        testing::SyntheticView(testing::WorkedExampleK(), 640, 480, fixtures::WorkedExamplePose(),
                               "lanes", 0.0, lanes.offsets, Distances(), 0.3, &rng);
    Frame f;
    f.id = "f" + std::to_string(i);
    f.time = i / 10.0;
    for (size_t k = 0; k < view.points.size(); ++k) {
      f.lines.push_back({"lanes", static_cast<int>(k), view.points[k]});
    }
    f.truth = fixtures::WorkedExamplePose();
    d.frames.push_back(f);
  }
  return d;
}

std::string Written(const Result& result) {
  std::ostringstream out;
  WriteResult(result, out);
  return out.str();
}

TEST(RefineEdges, NoFrameSeededGivesEveryFrameFailedWithItsReason) {
  // No frame can be solved in closed form (two lines without a known lateral; a line whose
  // points coincide): Refine reports every frame failed with its reason, as SolveDataset does,
  // instead of throwing for the whole dataset.
  Dataset dataset = LanesDataset(3, 1);
  dataset.frames[0].lines.resize(2);
  dataset.frames[1].lines.resize(2);
  for (auto& p : dataset.frames[2].lines[1].points) p = dataset.frames[2].lines[1].points[0];
  for (const RefineModel model : {RefineModel::kPerFrame, RefineModel::kMount}) {
    RefineOptions options;
    options.model = model;
    Result result;
    ASSERT_NO_THROW(result = Refine(dataset, options, "d.json")) << RefineModelName(model);
    EXPECT_EQ(result.method, "refined");
    EXPECT_EQ(result.dataset, "d.json");
    ASSERT_EQ(result.frames.size(), 3u);
    EXPECT_EQ(result.summary.frames, 3);
    EXPECT_EQ(result.summary.ok, 0);
    EXPECT_EQ(result.summary.failed, 3);
    EXPECT_FALSE(result.mount.has_value());
    for (const FrameResult& f : result.frames) {
      EXPECT_FALSE(f.ok);
      EXPECT_NE(f.error.find("frame " + f.id), std::string::npos) << f.error;
      EXPECT_NE(f.error.find("nothing seeds the refinement"), std::string::npos) << f.error;
    }
    EXPECT_NE(result.frames[0].error.find("known lateral"), std::string::npos)
        << result.frames[0].error;
    EXPECT_NE(result.frames[2].error.find("coincide"), std::string::npos) << result.frames[2].error;
    EXPECT_NO_THROW(Written(result));
  }
}

}  // namespace
}  // namespace groundcal
