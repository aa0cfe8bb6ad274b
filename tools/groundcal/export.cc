// groundcal export: a result's mount (or one frame's pose) for robotics software, or the
// camera's intrinsics as ROS camera_info (library: groundcal/export.h, groundcal/export_file.h).
//
// Frames: the parent is REP 103's base_link (x forward, y left, z up: groundcal's ground frame
// G, its origin moved by --base-link), the child the camera's optical frame (z forward, x right,
// y down: groundcal's camera frame), --camera-frame (default camera_optical_frame). ros and urdf
// are base_link -> optical frame; opencv and json are in G itself (ground_from_camera), so
// --base-link and --camera-frame are refused there. The camera's X where the pose has none (the
// usual case: X is not observed by lines along X) is --dataset's camera_position.x, else 0.
//
// A pose with a number held at its seed (the result's mount.unobservable: yaw and lateral of a
// mount refined without --heading-sigma / --lateral-sigma) is refused unless --allow-unobserved
// says to write it; the files then list those numbers as unobservable, without a sigma.
//
// camera_info: the image size and distortion come from --camera (any camera file) or --dataset
// (its camera), the one the result was solved with; where the result refined the intrinsics
// (`intrinsics`: refine --free-intrinsics), its fx, fy, cx, cy replace the file's.
#include "groundcal/export.h"

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "groundcal/camera.h"
#include "groundcal/dataset.h"
#include "groundcal/error.h"
#include "groundcal/export_file.h"
#include "groundcal/output_file.h"
#include "groundcal/result.h"

DECLARE_string(result);  // evaluate.cc
DECLARE_string(camera);  // detect.cc

DEFINE_string(format, "",
              "export: ros (a static transform: YAML and the static_transform_publisher command "
              "line), urdf (a fixed joint), opencv (cv::FileStorage YAML: rvec, tvec, 4x4, "
              "sigma), json (4x4 ground_from_camera and camera_from_ground), camera_info (the "
              "intrinsics as ROS camera_info YAML)");
DEFINE_string(frame, "", "export: the id of the frame whose pose to export");
DEFINE_string(base_link, "0,0,0",
              "export: ros, urdf: base_link's origin x,y,z in the ground frame, m (its axes are "
              "the ground frame's)");
DEFINE_string(camera_frame, groundcal::RobotFrames{}.camera,
              "export: ros, urdf: the name of the camera's optical frame (the child frame)");
DEFINE_string(camera_name, "camera", "export: camera_info: its camera_name");
DEFINE_bool(allow_unobserved, false,
            "export: write a pose with numbers the data did not observe (the result's "
            "mount.unobservable, held at their seed); without it such a pose is refused, exit 2");

namespace groundcal::cli {
namespace {

// Refuses a flag the format does not use, rather than leaving it without effect.
void RefuseFlag(const char* flag, const char* dashed, const std::string& applies_to,
                ExportFormat format) {
  if (FlagIsSet(flag)) {
    throw InputError(std::string("--") + dashed + " applies to --format " + applies_to +
                     ", not to " + ExportFormatName(format));
  }
}

RobotFrames FramesFromFlags() {
  RobotFrames frames;
  frames.camera = FLAGS_camera_frame;
  const std::vector<double> b = ParseNumbers(FLAGS_base_link, "base-link");
  if (b.size() != 3) {
    throw InputError("--base-link '" + FLAGS_base_link +
                     "': give three numbers x,y,z (base_link's origin in the ground frame, m)");
  }
  frames.base_link_in_ground = Eigen::Vector3d(b[0], b[1], b[2]);
  CheckFrameName(frames.camera, "--camera-frame");
  try {
    frames.Check();
  } catch (const InputError& e) {
    const bool camera = frames.camera == frames.parent;
    throw InputError(std::string(camera ? "--camera-frame: " : "--base-link: ") + e.what());
  }
  return frames;
}

// The camera that camera_info writes: --camera's or --dataset's, with the result's refined
// intrinsics where it has them.
CameraIntrinsics CameraForCameraInfo(const Result& result, const std::optional<Dataset>& dataset) {
  if (FLAGS_camera.empty() == !dataset) {
    throw InputError(
        "--format camera_info: give one of --camera CAM or --dataset D, the camera the result "
        "was solved with (a result holds no image size or distortion)");
  }
  CameraIntrinsics camera = dataset ? dataset->camera : ReadCameraFile(FLAGS_camera);
  const std::string from = dataset ? FLAGS_dataset : FLAGS_camera;
  if (result.intrinsics) {
    camera.fx = result.intrinsics->fx;
    camera.fy = result.intrinsics->fy;
    camera.cx = result.intrinsics->cx;
    camera.cy = result.intrinsics->cy;
    camera.Check(FLAGS_result, "intrinsics");
    LOG(INFO) << "camera_info: fx, fy, cx, cy refined by the result (" << FLAGS_result
              << "), image size and distortion from " << from;
  } else {
    LOG(INFO) << "camera_info: the camera of " << from << " (the result did not refine it)";
  }
  return camera;
}

int RunExport() {
  RequireFlag(FLAGS_result, "result");
  RequireFlag(FLAGS_format, "format");
  RequireFlag(FLAGS_out, "out");
  const ExportFormat format = ParseExportFormat(FLAGS_format);
  RefuseOutputOverInput(
      {{"--result", FLAGS_result}, {"--dataset", FLAGS_dataset}, {"--camera", FLAGS_camera}},
      {{"--out", FLAGS_out}});
  if (!UsesRobotFrames(format)) {
    RefuseFlag("base_link", "base-link", "ros or urdf", format);
    RefuseFlag("camera_frame", "camera-frame", "ros or urdf", format);
  }
  if (ExportsPose(format)) {
    RefuseFlag("camera", "camera", "camera_info", format);
    RefuseFlag("camera_name", "camera-name", "camera_info", format);
  } else {
    RefuseFlag("frame", "frame", "ros, urdf, opencv or json", format);
    RefuseFlag("allow_unobserved", "allow-unobserved", "ros, urdf, opencv or json", format);
  }
  const RobotFrames frames = FramesFromFlags();
  const Result result = ReadResultFile(FLAGS_result);
  std::optional<Dataset> dataset;
  if (!FLAGS_dataset.empty()) dataset = ReadDatasetFile(FLAGS_dataset);

  std::string text;
  std::string what;
  if (format == ExportFormat::kCameraInfo) {
    text = CameraInfoYaml(CameraForCameraInfo(result, dataset), FLAGS_camera_name);
    what = "the camera";
  } else {
    const ExportedPose pose =
        SelectPose(result, FLAGS_frame, dataset ? dataset->camera_x : 0.0, FLAGS_result);
    if (!FLAGS_allow_unobserved) CheckObservedForExport(pose, "--allow-unobserved");
    if (!pose.pose.x && !dataset) {
      LOG(INFO) << "the camera's X is 0: the result's pose has none, and --dataset D would give "
                   "its camera_position.x";
    }
    text = ExportPoseText(format, pose, frames);
    what = "the " + pose.of;
  }
  WriteFileAtomically(FLAGS_out, text);
  LOG(INFO) << "exported " << what << " of " << FLAGS_result << " as " << ExportFormatName(format)
            << " -> " << FLAGS_out;
  return kExitOk;
}

}  // namespace

const Verb& ExportVerb() {
  static const Verb verb = {
      "export",
      "groundcal export --result R --format ros|urdf|opencv|json|camera_info --out F "
      "[--frame ID] [--base-link x,y,z] [--camera-frame NAME] [--dataset D | --camera CAM] "
      "[--allow-unobserved]",
      "groundcal export --result road-refined.json --format ros --base-link -1.2,0,0.3 --out "
      "camera_tf.yaml",
      {"result", "format", "out", "frame", "base_link", "camera_frame", "dataset", "camera",
       "camera_name", "allow_unobserved"},
      &RunExport,
      nullptr,
      {{"frame", "", "the result's mount"}}};
  return verb;
}

}  // namespace groundcal::cli
