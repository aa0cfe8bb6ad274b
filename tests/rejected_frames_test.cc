// Frames a detector refused (`rejected`, dataset-format.md "Frames detected from images") stay in
// the dataset and are left out by solve and refine: not solved, not in the result.
#include <gtest/gtest.h>

#include <string>

#include "groundcal/closed_form.h"
#include "groundcal/dataset.h"
#include "groundcal/refine.h"
#include "test_util.h"

namespace groundcal {
namespace {

Dataset Example() {
  return ReadDatasetFile(testing::SourcePath("datasets/examples/undulating_road.json"));
}

TEST(RejectedFrames, SolveAndRefineLeaveThemOut) {
  Dataset dataset = Example();
  ASSERT_GE(dataset.frames.size(), 3u);
  const std::string refused = dataset.frames[1].id;
  dataset.frames[1].rejected = "the lines do not agree on one pose";
  // Lines a solver would choke on: every point of the frame at one pixel.
  for (LineObservation& line : dataset.frames[1].lines)
    for (auto& p : line.points) p = line.points.front();
  for (const Result& result : {SolveDataset(dataset), Refine(dataset)}) {
    EXPECT_EQ(result.frames.size(), dataset.frames.size() - 1) << result.method;
    EXPECT_EQ(result.summary.failed, 0) << result.method;
    for (const FrameResult& f : result.frames) EXPECT_NE(f.id, refused) << result.method;
  }
}

TEST(RejectedFrames, EveryFrameRejectedGivesAnEmptyResult) {
  Dataset dataset = Example();
  for (Frame& f : dataset.frames) f.rejected = "no line set found";
  for (const Result& result : {SolveDataset(dataset), Refine(dataset)}) {
    EXPECT_TRUE(result.frames.empty()) << result.method;
    EXPECT_EQ(result.summary.frames, 0) << result.method;
  }
}

TEST(RejectedFrames, NoCopyWhenNoneIsRejected) {
  const Dataset dataset = Example();
  Dataset storage;
  std::size_t rejected = 7;
  EXPECT_EQ(&WithoutRejectedFrames(dataset, &storage, &rejected), &dataset);
  EXPECT_EQ(rejected, 0u);
  EXPECT_TRUE(storage.frames.empty());
}

}  // namespace
}  // namespace groundcal
