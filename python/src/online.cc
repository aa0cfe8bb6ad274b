// The online calibrator (groundcal track) from Python: an OnlineCalibrator fed one frame at a
// time, each update giving the estimate that track writes as one JSON line.
#include "groundcal/online.h"

#include <optional>
#include <string>

#include "bindings.h"
#include "groundcal/error.h"
#include "groundcal/pose_parameter.h"
#include "groundcal/track_estimate.h"

namespace groundcal::python {
namespace {

// {"pitch": (-10, -2), ...}: the mount's limits (track --limits).
std::vector<MountLimit> LimitsOf(const py::dict& limits) {
  std::vector<MountLimit> out;
  for (const auto& [key, value] : limits) {
    const std::string name = py::str(key);
    const std::optional<PoseParameter> parameter = FindPoseParameter(name);
    if (!parameter) {
      throw InputError("limits: '" + name + "' is not one of yaw, pitch, roll, height, lateral");
    }
    MountLimit limit;
    limit.parameter = *parameter;
    std::pair<double, double> range;
    try {
      range = value.cast<std::pair<double, double>>();
    } catch (const py::cast_error&) {
      throw InputError("limits: '" + name + "': expected (min, max), got " +
                       py::repr(value).cast<std::string>());
    }
    limit.min = range.first;
    limit.max = range.second;
    out.push_back(limit);
  }
  return out;
}

}  // namespace

void BindOnline(py::module_& m) {
  using py::arg;
  py::class_<OnlineEstimate>(m, "OnlineEstimate",
                             "One frame's answer of the online calibrator (groundcal track's JSON "
                             "line, 'Track output').")
      .def_readonly("id", &OnlineEstimate::id)
      .def_readonly("time", &OnlineEstimate::time)
      .def_readonly("used", &OnlineEstimate::used)
      .def_readonly("reason", &OnlineEstimate::reason)
      .def_readonly("warnings", &OnlineEstimate::warnings)
      .def_readonly("pose", &OnlineEstimate::pose, "this frame's compensated pose")
      .def_readonly("sigma", &OnlineEstimate::sigma)
      .def_readonly("mount", &OnlineEstimate::mount, "the mount so far")
      .def_readonly("mount_sigma", &OnlineEstimate::mount_sigma)
      .def_property_readonly("unobservable",
                             [](const OnlineEstimate& e) {
                               std::vector<std::string> names;
                               for (const PoseParameter p : e.unobservable) {
                                 names.push_back(PoseParameterName(p));
                               }
                               return names;
                             })
      .def_property_readonly(
          "state", [](const OnlineEstimate& e) { return std::string(TrackStateName(e.state)); },
          "calibrating, valid, recalibrating or invalid")
      .def_readonly("progress", &OnlineEstimate::progress)
      .def_readonly("state_reason", &OnlineEstimate::state_reason)
      .def_readonly("frames_used", &OnlineEstimate::frames_used)
      .def_readonly("change_chi2", &OnlineEstimate::change_chi2)
      .def_readonly("latency_ms", &OnlineEstimate::latency_ms)
      .def("json", &TrackEstimateJson, "groundcal track's JSON line of this estimate.");

  const OnlineOptions d;
  py::class_<OnlineCalibrator>(
      m, "OnlineCalibrator",
      "groundcal track's estimator: a fixed-lag smoother of the mount model, fed one frame at a "
      "time (include/groundcal/online.h). The keyword arguments are track's flags.")
      .def(py::init([](const Dataset& header, int window, int min_frames,
                       const std::array<double, 5>& target_sigma, double correlation_time,
                       int confirm_frames, int change_frames, double change_threshold,
                       int change_confirm, const py::object& process_noise, double memory,
                       double change_calibration, double detect_seconds, const py::dict& limits,
                       const std::string& loss, double loss_scale, double pixel_sigma,
                       double body_pitch_sigma, double body_roll_sigma, double body_heave_sigma,
                       const py::object& heading_sigma, const py::object& lateral_sigma,
                       int threads, int max_iterations) {
             OnlineOptions o;
             o.window = window;
             o.min_frames = min_frames;
             o.target_sigma = target_sigma;
             o.correlation_time = correlation_time;
             o.confirm_frames = confirm_frames;
             o.change_frames = change_frames;
             o.change_threshold = change_threshold;
             o.change_confirm = change_confirm;
             if (!process_noise.is_none()) {
               o.process_noise = process_noise.cast<std::array<double, 5>>();
             }
             o.memory = memory;
             o.change_calibration = change_calibration;
             o.detect_seconds = detect_seconds;
             o.limits = LimitsOf(limits);
             o.refine.loss = ParseLossType(loss);
             o.refine.loss_scale = loss_scale;
             o.refine.pixel_sigma = pixel_sigma;
             o.refine.body_pitch_sigma = body_pitch_sigma;
             o.refine.body_roll_sigma = body_roll_sigma;
             o.refine.body_heave_sigma = body_heave_sigma;
             o.refine.heading_sigma = PriorSigma(heading_sigma, "heading_sigma");
             o.refine.lateral_sigma = PriorSigma(lateral_sigma, "lateral_sigma");
             o.refine.threads = threads;
             o.refine.max_iterations = max_iterations;
             o.Check();
             py::gil_scoped_release unlocked;
             return std::make_unique<OnlineCalibrator>(header, o);
           }),
           arg("header"), py::kw_only(), arg("window") = d.window, arg("min_frames") = d.min_frames,
           arg("target_sigma") = d.target_sigma, arg("correlation_time") = d.correlation_time,
           arg("confirm_frames") = d.confirm_frames, arg("change_frames") = d.change_frames,
           arg("change_threshold") = d.change_threshold, arg("change_confirm") = d.change_confirm,
           arg("process_noise") = py::none(), arg("memory") = d.memory,
           arg("change_calibration") = d.change_calibration,
           arg("detect_seconds") = d.detect_seconds, arg("limits") = py::dict(),
           arg("loss") = LossTypeName(d.refine.loss), arg("loss_scale") = d.refine.loss_scale,
           arg("pixel_sigma") = d.refine.pixel_sigma,
           arg("body_pitch_sigma") = d.refine.body_pitch_sigma,
           arg("body_roll_sigma") = d.refine.body_roll_sigma,
           arg("body_heave_sigma") = d.refine.body_heave_sigma,
           arg("heading_sigma") = PriorSigmaDefault(d.refine.heading_sigma),
           arg("lateral_sigma") = PriorSigmaDefault(d.refine.lateral_sigma),
           arg("threads") = d.refine.threads, arg("max_iterations") = d.refine.max_iterations,
           "`header`: a dataset's camera and line sets (its frames are not used). `limits`: "
           "{'pitch': (min, max), ...} in degrees and metres. `process_noise`: five numbers "
           "(deg/sqrt(s), m/sqrt(s)), or None for the drive's own (`memory` seconds).")
      .def("update", &OnlineCalibrator::Update, arg("frame"),
           py::call_guard<py::gil_scoped_release>(),
           "The estimate after this frame (frames in order of time).");
}

}  // namespace groundcal::python
