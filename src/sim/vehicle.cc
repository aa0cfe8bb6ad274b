// The vehicle's motion: the body from the four wheel contacts, the camera on the body, and the
// drive along the road.
#include "vehicle.h"

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>

#include "groundcal/pose.h"

namespace groundcal {

GroundPose MountOptions::Pose() const { return GroundPose{yaw, pitch, roll, height, lateral, x}; }

FrameMotion VehicleOnRoad(const RoadProfile& road, const VehicleOptions& vehicle, double x,
                          double y, double heading_deg) {
  FrameMotion m;
  m.x = x;
  m.y = y;
  m.heading_deg = heading_deg;
  const double psi = heading_deg * kDegToRad;
  const Eigen::Vector2d forward(std::cos(psi), std::sin(psi));
  const Eigen::Vector2d left(-forward.y(), forward.x());
  const Eigen::Vector2d rear(x, y);
  const Eigen::Vector2d half_track = 0.5 * vehicle.track * left;
  const Eigen::Vector2d front = rear + vehicle.wheelbase * forward;
  const std::array<Eigen::Vector2d, 4> wheels = {rear + half_track, rear - half_track,
                                                 front + half_track, front - half_track};
  for (size_t i = 0; i < 4; ++i) {
    m.contacts[i] = SurfaceElevation(road, vehicle.track, wheels[i].x(), wheels[i].y());
  }
  const auto& z = m.contacts;  // rear-left, rear-right, front-left, front-right
  // The least-squares plane through the four corners of the wheel rectangle: its slopes along
  // the heading and across it are differences of the axle and side means.
  m.heave = 0.25 * (z[0] + z[1] + z[2] + z[3]);
  const double slope_forward = ((z[2] + z[3]) - (z[0] + z[1])) / (2.0 * vehicle.wheelbase);
  const double slope_left = ((z[0] + z[2]) - (z[1] + z[3])) / (2.0 * vehicle.track);
  const double pitch = std::atan(slope_forward);
  // The body's left axis Rz Ry(-pitch) Rx(roll) e_y lies in the plane when
  // tan(roll) = slope_left * cos(pitch).
  const double roll = std::atan(slope_left * std::cos(pitch));
  m.pitch_deg = pitch * kRadToDeg;
  m.roll_deg = roll * kRadToDeg;
  return m;
}

GroundFromCamera CameraInRoadFrame(const MountOptions& mount, const VehicleOptions& vehicle,
                                   const FrameMotion& motion) {
  // The body rotation has the GroundFromCameraRotation form without the axis swap N.
  const Eigen::Matrix3d body_rotation =
      GroundFromCameraRotation(motion.heading_deg * kDegToRad, motion.pitch_deg * kDegToRad,
                               motion.roll_deg * kDegToRad) *
      CameraAxesInGround().transpose();
  const double psi = motion.heading_deg * kDegToRad;
  const Eigen::Vector3d centre(motion.x + 0.5 * vehicle.wheelbase * std::cos(psi),
                               motion.y + 0.5 * vehicle.wheelbase * std::sin(psi), motion.heave);
  // The body origin (the rear axle centre, on the body plane) from the body centre.
  const Eigen::Vector3d body_origin =
      centre - body_rotation * Eigen::Vector3d(0.5 * vehicle.wheelbase, 0.0, 0.0);
  const GroundFromCamera body_from_camera = GroundFromCamera::FromPose(mount.Pose(), mount.x);
  GroundFromCamera camera;
  camera.rotation = body_rotation * body_from_camera.rotation;
  camera.translation = body_origin + body_rotation * body_from_camera.translation;
  return camera;
}

namespace sim {

double FrameTime(const DriveOptions& drive, int frame) { return frame / drive.fps; }

FrameMotion DriveMotion(const RoadProfile& road, const VehicleOptions& vehicle,
                        const DriveOptions& drive, int frame) {
  const Wander& lateral = drive.lateral_wander;
  const Wander& heading = drive.heading_wander;
  const double s = drive.speed * FrameTime(drive, frame);  // distance travelled
  const double lateral_phase = 2.0 * kPi * s / lateral.wavelength + lateral.phase_deg * kDegToRad;
  const double y = lateral.amplitude * std::sin(lateral_phase);
  const double dy_ds = lateral.amplitude * 2.0 * kPi / lateral.wavelength * std::cos(lateral_phase);
  const double heading_deg = std::atan(dy_ds) * kRadToDeg +
                             heading.amplitude * std::sin(2.0 * kPi * s / heading.wavelength +
                                                          heading.phase_deg * kDegToRad);
  return VehicleOnRoad(road, vehicle, drive.start_x + s, y, heading_deg);
}

}  // namespace sim
}  // namespace groundcal
