// The files of `groundcal export` (the maths: export.h). Each writer returns the whole text, for
// WriteFileAtomically; numbers are written so that they read back to the same double (the
// shortest such decimal, or OpenCV's "%.16e").
//
//   ros          YAML: a geometry_msgs/TransformStamped (header.frame_id, child_frame_id,
//                transform.translation, transform.rotation as a quaternion x, y, z, w with
//                w >= 0), the ROS 2 command line of tf2_ros' static_transform_publisher, and a
//                `groundcal` block (the pose numbers, sigma, base_link's origin in G);
//   urdf         a <robot> with the two links and the fixed <joint> between them:
//                <origin xyz="..." rpy="..."/> (URDF's fixed-axis roll, pitch, yaw), sigma in a
//                comment;
//   opencv       cv::FileStorage YAML: rvec, tvec (camera_from_ground, what cv::solvePnP returns
//                and cv::projectPoints takes), the 4x4 ground_from_camera and camera_from_ground,
//                the pose numbers and sigma;
//   json         the 4x4 ground_from_camera and camera_from_ground (rows), the pose, sigma;
//   camera_info  the intrinsics as ROS's camera_calibration_parsers write them.
//
// The pose formats' ground frame is G; ros and urdf are relative to `RobotFrames::parent`
// (base_link: G's axes, its origin at base_link_in_ground).
#pragma once

#include <string>

#include "groundcal/camera.h"
#include "groundcal/export.h"

namespace groundcal {

enum class ExportFormat { kRos, kUrdf, kOpenCv, kJson, kCameraInfo };
const char* ExportFormatName(ExportFormat format);
// "ros", "urdf", "opencv", "json", "camera_info"; throws InputError "format: 'x' is not one of
// ros, urdf, opencv, json, camera_info".
ExportFormat ParseExportFormat(const std::string& name);
// Whether the format carries a pose (all but camera_info), and whether it is relative to the
// robot's frames (ros, urdf) rather than to G.
bool ExportsPose(ExportFormat format);
bool UsesRobotFrames(ExportFormat format);

// tf2_ros' static_transform_publisher for ROS 2, named arguments (the positional form is
// deprecated since ROS 2 Humble, and its 6- and 7-number forms take yaw-pitch-roll or a
// quaternion by their count alone):
//   ros2 run tf2_ros static_transform_publisher --x X --y Y --z Z --qx QX --qy QY --qz QZ
//       --qw QW --frame-id PARENT --child-frame-id CAMERA
std::string StaticTransformPublisherCommand(const GroundFromCamera& parent_from_camera,
                                            const RobotFrames& frames);

std::string RosTransformYaml(const ExportedPose& pose, const RobotFrames& frames);
std::string UrdfJointXml(const ExportedPose& pose, const RobotFrames& frames);
std::string OpenCvExportYaml(const ExportedPose& pose);
std::string ExportJson(const ExportedPose& pose);

// The text of a pose format (ros, urdf, opencv, json: one of the above); InputError for
// camera_info, which is CameraInfoYaml's.
std::string ExportPoseText(ExportFormat format, const ExportedPose& pose,
                           const RobotFrames& frames);

// ROS's camera_info YAML, in camera_calibration_parsers' layout: image_width, image_height,
// camera_name, camera_matrix, distortion_model, distortion_coefficients, rectification_matrix
// (identity), projection_matrix ([K | 0]: a monocular camera). The distortion model is
// plumb_bob (none, 4 or 5 coefficients, written as 5) or rational_polynomial (8); a camera with
// more coefficients whose s1..s4, tau_x, tau_y are zero is written with its first 8. Throws
// InputError when the camera's distortion has non-zero thin-prism or tilt coefficients (ROS has
// no model for them) or when `camera_name` is not a name (RobotFrames' rule).
std::string CameraInfoYaml(const CameraIntrinsics& camera, const std::string& camera_name);

}  // namespace groundcal
