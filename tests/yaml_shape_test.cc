// The YAML shape check that keeps OpenCV's parser away from files it loops on
// (src/io/yaml_shape.h).
#include "../src/io/yaml_shape.h"

#include <gtest/gtest.h>

#include <string>

#include "groundcal/error.h"

namespace groundcal::internal {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    CheckYamlIsOneMapping("c.yml", text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlShape, CameraFilesPass) {
  // OpenCV's calibration sample and ROS camera_info, as they are written.
  EXPECT_EQ(ErrorOf("%YAML:1.0\n---\ncalibration_time: \"x\"\nimage_width: 640\n"
                    "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                    "   data: [ 1., 0., 3.,\n       0., 1., 2., 0., 0., 1. ]\n"),
            "");
  EXPECT_EQ(ErrorOf("image_width: 640\n# a comment\n\ncamera_name: narrow_stereo\n"
                    "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 3, 0, 1, 2, 0, 0, 1]\n"
                    "distortion_model: plumb_bob\n"),
            "");
  EXPECT_EQ(ErrorOf(""), "");
}

TEST(YamlShape, ShapesOpenCvLoopsOnAreRefused) {
  // Found by the camera fuzz harness: cv::FileStorage never returns on it.
  EXPECT_EQ(ErrorOf("%YAML:1.\n -e\ng\n-"),
            "c.yml: line 2: the first entry is indented (a YAML camera file is one mapping whose "
            "keys start at column 0)");
  EXPECT_EQ(ErrorOf("%YAML:1.0\n- a\n- b\n"),
            "c.yml: line 2: '-' at column 0 does not start a key (a YAML camera file is one "
            "mapping whose keys start at column 0)");
  EXPECT_EQ(ErrorOf("a: 1\n...\ng\n-").rfind("c.yml: line 2: a second YAML document", 0), 0u);
  EXPECT_EQ(ErrorOf("a: 1\n---\nb: 2\n").rfind("c.yml: line 2: a second YAML document", 0), 0u);
  EXPECT_EQ(ErrorOf("a: 1\n\x01: 2\n").rfind("c.yml: line 2: byte 0x01 at column 0", 0), 0u);
}

TEST(YamlShape, XmlAndJsonAreNotYaml) {
  EXPECT_FALSE(LooksLikeYaml("  \n<?xml version=\"1.0\"?>"));
  EXPECT_FALSE(LooksLikeYaml("{\"a\": 1}"));
  EXPECT_TRUE(LooksLikeYaml("%YAML:1.0\na: 1\n"));
  EXPECT_TRUE(LooksLikeYaml("image_width: 640\n"));
}

}  // namespace
}  // namespace groundcal::internal
