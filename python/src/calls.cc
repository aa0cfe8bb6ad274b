// The work: solve (the closed form), refine (Ceres), simulate, detect on NumPy images, and
// calibrate (detect, then refine with a calibration's defaults). Options are keyword arguments
// with the command line's names and defaults (RefineOptions' own). The GIL is released while
// the library works.
#include <opencv2/core.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "bindings.h"
#include "groundcal/calibration_file.h"
#include "groundcal/closed_form.h"
#include "groundcal/detect.h"
#include "groundcal/error.h"
#include "groundcal/model_check.h"
#include "groundcal/refine.h"
#include "groundcal/simulator.h"
#include "groundcal/target.h"

namespace groundcal::python {

// ---- refine's options ---------------------------------------------------------------------

double PriorSigma(const py::handle& value, const std::string& name) {
  if (value.is_none()) return kNoPrior;
  if (py::isinstance<py::str>(value)) {
    const std::string text = value.cast<std::string>();
    if (text == "none" || text == "inf") return kNoPrior;
    throw InputError(name + ": '" + text + "' is not a number or none");
  }
  try {
    return value.cast<double>();
  } catch (const py::cast_error&) {
    throw InputError(name + ": expected a number or None, got " +
                     py::repr(value).cast<std::string>());
  }
}

py::object PriorSigmaDefault(double sigma) {
  return sigma == kNoPrior ? py::object(py::none()) : py::object(py::float_(sigma));
}

namespace {

// free_intrinsics: "fx,fy" as on the command line, or a list of the names.
void SetFreeIntrinsics(const py::handle& value, RefineOptions* o) {
  std::vector<std::string> names;
  if (py::isinstance<py::str>(value)) {
    std::stringstream list(value.cast<std::string>());
    for (std::string name; std::getline(list, name, ',');) names.push_back(name);
  } else if (!value.is_none()) {
    for (const py::handle name : py::iter(value)) names.push_back(py::str(name));
  }
  o->SetFreeIntrinsics(names, "free_intrinsics");
}

// temporal_sigma: None (none), or five sigmas (yaw, pitch, roll deg; height, lateral m per
// sqrt(s)), each a number or None.
void SetTemporalSigma(const py::handle& value, RefineOptions* o) {
  o->temporal_sigma.fill(0.0);
  if (value.is_none()) return;
  const py::sequence sigmas = py::reinterpret_borrow<py::sequence>(value);
  if (!py::isinstance<py::sequence>(value) || py::len(sigmas) != 5) {
    throw InputError("temporal_sigma: give five numbers (yaw, pitch, roll, height, lateral)");
  }
  for (std::size_t k = 0; k < 5; ++k) {
    o->temporal_sigma[k] = PriorSigma(sigmas[k], "temporal_sigma[" + std::to_string(k) + "]");
  }
}

// The keyword arguments of refine and calibrate, in the order of `groundcal refine --help`'s
// flags (tools/groundcal/refine.cc), as the parameters, the values and the py::args with
// defaults from `d`. One list, three views: a name cannot go missing from one of them.
// calibrate's model is its own (None: the target's, CalibrationModel): the others after it.
#define GROUNDCAL_REFINE_PARAMETERS_AFTER_MODEL                                                  \
  const std::string &loss, double loss_scale, double pixel_sigma,                                \
      const py::object &estimate_offsets, const py::object &free_intrinsics,                     \
      const py::object &temporal_sigma, double body_pitch_sigma, double body_roll_sigma,         \
      double body_heave_sigma, const py::object &heading_sigma, const py::object &lateral_sigma, \
      const std::string &linear_solver, int threads, int max_iterations, bool covariance
#define GROUNDCAL_REFINE_PARAMETERS \
  const std::string &model, GROUNDCAL_REFINE_PARAMETERS_AFTER_MODEL
#define GROUNDCAL_REFINE_VALUES                                                            \
  model, loss, loss_scale, pixel_sigma, estimate_offsets, free_intrinsics, temporal_sigma, \
      body_pitch_sigma, body_roll_sigma, body_heave_sigma, heading_sigma, lateral_sigma,   \
      linear_solver, threads, max_iterations, covariance
#define GROUNDCAL_REFINE_ARGS(d, offsets_default) \
  py::arg("model") = RefineModelName(d.model), GROUNDCAL_REFINE_ARGS_AFTER_MODEL(d, offsets_default)
#define GROUNDCAL_REFINE_ARGS_AFTER_MODEL(d, offsets_default)                                   \
  py::arg("loss") = LossTypeName(d.loss), py::arg("loss_scale") = d.loss_scale,                 \
  py::arg("pixel_sigma") = d.pixel_sigma, py::arg("estimate_offsets") = offsets_default,        \
  py::arg("free_intrinsics") = "", py::arg("temporal_sigma") = py::none(),                      \
  py::arg("body_pitch_sigma") = d.body_pitch_sigma,                                             \
  py::arg("body_roll_sigma") = d.body_roll_sigma,                                               \
  py::arg("body_heave_sigma") = d.body_heave_sigma,                                             \
  py::arg("heading_sigma") = PriorSigmaDefault(d.heading_sigma),                                \
  py::arg("lateral_sigma") = PriorSigmaDefault(d.lateral_sigma),                                \
  py::arg("linear_solver") = LinearSolverName(d.linear_solver), py::arg("threads") = d.threads, \
  py::arg("max_iterations") = d.max_iterations, py::arg("covariance") = d.covariance

// RefineOptions from the keyword arguments; estimate_offsets None: OffsetsMeasured(dataset).
RefineOptions OptionsOf(const Dataset& dataset, GROUNDCAL_REFINE_PARAMETERS) {
  RefineOptions o;
  o.model = ParseRefineModel(model);
  o.loss = ParseLossType(loss);
  o.loss_scale = loss_scale;
  o.pixel_sigma = pixel_sigma;
  if (!estimate_offsets.is_none() && !py::isinstance<py::bool_>(estimate_offsets)) {
    throw InputError("estimate_offsets: expected True, False or None, got " +
                     py::repr(estimate_offsets).cast<std::string>());
  }
  o.estimate_offsets =
      estimate_offsets.is_none() ? OffsetsMeasured(dataset) : estimate_offsets.cast<bool>();
  SetFreeIntrinsics(free_intrinsics, &o);
  SetTemporalSigma(temporal_sigma, &o);
  o.body_pitch_sigma = body_pitch_sigma;
  o.body_roll_sigma = body_roll_sigma;
  o.body_heave_sigma = body_heave_sigma;
  o.heading_sigma = PriorSigma(heading_sigma, "heading_sigma");
  o.lateral_sigma = PriorSigma(lateral_sigma, "lateral_sigma");
  o.linear_solver = ParseLinearSolver(linear_solver);
  o.threads = threads;
  o.max_iterations = max_iterations;
  o.covariance = covariance;
  o.Check();
  return o;
}

// ---- images ---------------------------------------------------------------------------------

// A NumPy image (H x W, or H x W x C with C = 1, 3 or 4 as BGR(A); uint8 or uint16) as a cv::Mat
// over the array's memory, which `keep` holds (a C-contiguous copy when the array is not one).
cv::Mat MatOf(const py::handle& image, py::array* keep, const std::string& what) {
  const py::array array = py::array::ensure(image);
  if (!array) throw InputError(what + ": expected a NumPy image array");
  // By kind and size, not by the dtype object's identity (an unpickled array has its own).
  int depth = -1;
  const py::dtype dtype = array.dtype();
  if (dtype.kind() == 'u' && dtype.itemsize() == 1) depth = CV_8U;
  if (dtype.kind() == 'u' && dtype.itemsize() == 2) depth = CV_16U;
  if (depth < 0) {
    throw InputError(what + ": the image's dtype is " + py::str(array.dtype()).cast<std::string>() +
                     ", expected uint8 or uint16");
  }
  const py::ssize_t channels = array.ndim() == 3 ? array.shape(2) : 1;
  if (array.ndim() != 2 && array.ndim() != 3) {
    throw InputError(what + ": expected an H x W or H x W x C image (C = 1, 3 or 4), got " +
                     std::to_string(array.ndim()) + " dimensions");
  }
  if (channels != 1 && channels != 3 && channels != 4) {
    throw InputError(what + ": expected an H x W or H x W x C image (C = 1, 3 or 4), got " +
                     std::to_string(channels) + " channels");
  }
  *keep = depth == CV_8U ? py::array(py::array_t<std::uint8_t, py::array::c_style>::ensure(array))
                         : py::array(py::array_t<std::uint16_t, py::array::c_style>::ensure(array));
  return cv::Mat(static_cast<int>(array.shape(0)), static_cast<int>(array.shape(1)),
                 CV_MAKETYPE(depth, static_cast<int>(channels)),
                 // The detector takes the image as const cv::Mat& and never writes to it (a
                 // read-only array, as PIL gives, is fine).
                 const_cast<void*>(keep->data()));
}

// The frame ids: `ids[i]`, or the index with six digits (as a video's frames are named).
std::string IdOf(const py::object& ids, std::size_t i) {
  if (!ids.is_none()) return py::str(ids[py::int_(i)]);
  char text[32];
  std::snprintf(text, sizeof text, "%06zu", i);
  return text;
}

// The frames of a sequence of images, as groundcal detect finds them (SequenceDetector, then
// SelectFrames), into a dataset with the detector's header.
Dataset DetectSequence(const py::iterable& images, const CameraIntrinsics& camera,
                       const Target& target, const py::object& ids, const py::object& times,
                       int whole_image_every) {
  if (whole_image_every < 1) throw InputError("whole_image_every: must be 1 or more");
  std::optional<Detector> detector;
  {
    py::gil_scoped_release unlocked;
    detector.emplace(camera, target);
  }
  SequenceDetector sequence(*detector, whole_image_every);
  std::vector<FrameDetection> detections;
  std::size_t i = 0;
  for (const py::handle image : images) {
    const std::string id = IdOf(ids, i);
    py::array keep;
    const cv::Mat mat = MatOf(image, &keep, "images[" + std::to_string(i) + "]");
    std::optional<double> time;
    if (!times.is_none()) time = times[py::int_(i)].cast<double>();
    {
      py::gil_scoped_release unlocked;
      FrameDetection detection = sequence.Next(mat, id);
      std::vector<DetectedSegment>().swap(detection.segments);
      detection.frame.time = time;
      detections.push_back(std::move(detection));
    }
    ++i;
  }
  if (detections.empty()) throw InputError("images: no image given");
  py::gil_scoped_release unlocked;
  SelectFrames(detections);
  Dataset dataset = detector->DatasetHeader();
  for (FrameDetection& d : detections) dataset.frames.push_back(std::move(d.frame));
  return dataset;
}

// What calibrate gives: the detections, the closed form, the refinement and the calibration.
struct CalibrationRun {
  Dataset dataset;
  Result closed_form;
  Result refined;
  Calibration calibration;
};

}  // namespace

void BindCalls(py::module_& m) {
  using py::arg;
  const auto release = py::call_guard<py::gil_scoped_release>();
  const ClosedFormOptions cf;
  m.def(
      "solve",
      [](const Dataset& dataset, const std::string& situation, const std::string& multi_set,
         bool reject_outliers, double outlier_threshold, const std::string& name) {
        ClosedFormOptions o;
        o.situation = ParseSituation(situation);
        o.multi_set = ParseMultiSetMode(multi_set);
        o.reject_outliers = reject_outliers;
        o.outlier_threshold = outlier_threshold;
        o.Check();
        return SolveDataset(dataset, o, name);
      },
      arg("dataset"), arg("situation") = SituationName(cf.situation),
      arg("multi_set") = MultiSetModeName(cf.multi_set),
      arg("reject_outliers") = cf.reject_outliers, arg("outlier_threshold") = cf.outlier_threshold,
      arg("dataset_name") = "", release,
      "Every frame in closed form (groundcal solve): situation auto|a|b|c|d|e, multi_set "
      "all|best. A frame that cannot be solved is in the result with ok False and its error.");

  const RefineOptions d;
  m.def(
      "refine",
      [](const Dataset& dataset, GROUNDCAL_REFINE_PARAMETERS, const py::object& initial,
         const std::string& name) {
        const RefineOptions o = OptionsOf(dataset, GROUNDCAL_REFINE_VALUES);
        if (initial.is_none()) {
          py::gil_scoped_release unlocked;
          return Refine(dataset, o, name);
        }
        const auto seeds = initial.cast<std::vector<std::optional<GroundPose>>>();
        if (seeds.size() != dataset.frames.size()) {
          throw InputError("initial: " + std::to_string(seeds.size()) + " poses for " +
                           std::to_string(dataset.frames.size()) + " frames");
        }
        py::gil_scoped_release unlocked;
        return Refine(dataset, seeds, o, name);
      },
      arg("dataset"), py::kw_only(), GROUNDCAL_REFINE_ARGS(d, false), arg("initial") = py::none(),
      arg("dataset_name") = "",
      "The closed form of every frame, then all frames refined together with Ceres (groundcal "
      "refine; the keyword arguments are its flags, with their defaults). model per_frame|mount; "
      "loss trivial|huber|cauchy|soft_l1; a prior's sigma None for none; free_intrinsics 'fx,fy' "
      "or a list; temporal_sigma None or five sigmas. `initial`: a pose (or None) per frame to "
      "start from instead of the closed form. Raises DegenerateError when the solver fails.");

  m.def(
      "simulate",
      [](const py::object& scenario) {
        Scenario s;
        if (py::isinstance<Scenario>(scenario)) {
          s = scenario.cast<Scenario>();
        } else if (py::isinstance<py::dict>(scenario)) {
          std::istringstream text(
              py::module_::import("json").attr("dumps")(scenario).cast<std::string>());
          s = ReadScenario(text, "<scenario>");
        } else {
          s = ReadScenarioFile(
              py::str(py::module_::import("os").attr("fspath")(scenario)).cast<std::string>());
        }
        py::gil_scoped_release unlocked;
        return Simulate(s);
      },
      arg("scenario"),
      "The dataset a scenario records (groundcal simulate): a Scenario, a scenario file's path, "
      "or a dict of the scenario's JSON.");

  py::class_<Detector>(m, "Detector",
                       "The markings of a target in images of a camera (groundcal detect's "
                       "detector).")
      .def(py::init<const CameraIntrinsics&, const Target&>(), arg("camera"), arg("target"),
           release)
      .def(
          "detect",
          [](const Detector& detector, const py::object& image, const std::string& id,
             const std::optional<GroundPose>& prior) {
            py::array keep;
            const cv::Mat mat = MatOf(image, &keep, "image");
            py::gil_scoped_release unlocked;
            return detector.Detect(mat, id, prior).frame;
          },
          arg("image"), arg("id") = "000000", arg("prior") = py::none(),
          "The frame of one image (uint8 or uint16, H x W or H x W x C as BGR(A), the camera's "
          "size): its lines, or `rejected` with the reason. `prior` narrows the search.")
      .def("dataset_header", &Detector::DatasetHeader,
           "A dataset with the camera and the detection's line sets, no frames.");

  m.def("detect", &DetectSequence, arg("images"), arg("camera"), arg("target"),
        arg("ids") = py::none(), arg("times") = py::none(),
        arg("whole_image_every") = SequenceDetector::kWholeImageEvery,
        "The frames of a sequence of images (an iterable of NumPy arrays) as groundcal detect "
        "finds them, frame selection included: a dataset. `ids` and `times` per image, "
        "optional (ids default to the index with six digits).");

  py::class_<Calibration>(m, "Calibration", "calibration.yaml's content (groundcal calibrate).")
      .def_readonly("model", &Calibration::model)
      .def_readonly("pose", &Calibration::pose)
      .def_readonly("sigma", &Calibration::sigma)
      .def_readonly("pose_from", &Calibration::pose_from)
      .def_readonly("unobservable", &Calibration::unobservable)
      .def_readonly("camera_x", &Calibration::camera_x)
      .def_readonly("camera", &Calibration::camera)
      .def_readonly("rms_px", &Calibration::rms_px)
      .def_readonly("frames", &Calibration::frames)
      .def_readonly("used", &Calibration::used)
      .def_readonly("refused", &Calibration::refused)
      .def_readonly("checked", &Calibration::checked)
      .def_readonly("per_frame_rms_px", &Calibration::per_frame_rms_px)
      .def_readonly("problem", &Calibration::problem,
                    "empty when the model fits the frames; else why the pose is no answer")
      .def_readonly("model_choice", &Calibration::model_choice)
      .def("yaml", &CalibrationYaml, "calibration.yaml's text.");
  py::class_<CalibrationRun>(m, "CalibrationRun", "What calibrate gives.")
      .def_readonly("dataset", &CalibrationRun::dataset, "the detections")
      .def_readonly("closed_form", &CalibrationRun::closed_form)
      .def_readonly("refined", &CalibrationRun::refined)
      .def_readonly("calibration", &CalibrationRun::calibration);

  const RefineOptions c = CalibrationDefaults();
  m.def(
      "calibrate",
      [](const py::iterable& images, const CameraIntrinsics& camera, const Target& target,
         const std::optional<std::string>& model_given, GROUNDCAL_REFINE_PARAMETERS_AFTER_MODEL,
         const py::object& ids, const py::object& times) {
        // The model: the one given, or the target's (the command line's choice).
        const std::string model =
            model_given ? *model_given : RefineModelName(CalibrationModel(target));
        // The options checked before the images are searched (minutes, for a long recording):
        // estimate_offsets None looks at the target's line sets, which the detections have.
        Dataset target_sets;
        target_sets.line_sets = target.DatasetLineSets();
        const RefineOptions o = OptionsOf(target_sets, GROUNDCAL_REFINE_VALUES);
        CalibrationRun run;
        run.dataset =
            DetectSequence(images, camera, target, ids, times, SequenceDetector::kWholeImageEvery);
        {
          py::gil_scoped_release unlocked;
          run.closed_form = SolveDataset(run.dataset, ClosedFormOptions{}, "<images>");
          run.refined = Refine(run.dataset, o, "<images>");
          // The answer checked against what the frames show, as the command line does.
          const ModelCheck check = CheckModel(run.dataset, run.refined, o, "model='per_frame'");
          run.calibration = CalibrationFromResult(run.dataset, run.refined, camera);
          run.calibration.checked = true;
          run.calibration.per_frame_rms_px = check.per_frame_rms_px;
          run.calibration.problem = check.problem;
          if (!model_given)
            run.calibration.model_choice = CalibrationModelChoice(target, "model='mount'");
          run.calibration.version = GROUNDCAL_VERSION;
          run.calibration.command_line = "groundcal.calibrate (Python)";
        }
        // A model that does not fit is no answer: a warning (UserWarning) with the command
        // line's sentence; calibration.problem holds it.
        if (!run.calibration.problem.empty()) {
          py::module_::import("warnings")
              .attr("warn")("groundcal.calibrate: not an answer: " + run.calibration.problem,
                            py::module_::import("builtins").attr("UserWarning"), 1);
        }
        return run;
      },
      arg("images"), arg("camera"), arg("target"), py::kw_only(), arg("model") = py::none(),
      GROUNDCAL_REFINE_ARGS_AFTER_MODEL(c, py::none()), arg("ids") = py::none(),
      arg("times") = py::none(),
      "detect, the closed form and refine with a calibration's defaults (groundcal calibrate: "
      "model None: the per-frame model for a chessboard target, the mount model otherwise; a "
      "Cauchy loss, every core; estimate_offsets None: when the target's offsets have a sigma), "
      "and the calibration, checked: where the model does not explain the frames (a mount that "
      "the frames do not share, residuals far above a given pixel_sigma), a UserWarning with the "
      "reason, which calibration.problem holds.");
}

}  // namespace groundcal::python
