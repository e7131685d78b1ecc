// The calibration from images: observes every view (stages 1 and 3), then runs the solver.
#include "gridlight/calibration/procam_calibration.hpp"

#include "gridlight/core/error.hpp"

namespace gridlight {

ProcamCalibration calibrate_procam(const std::vector<ProcamViewImages>& views, const ProcamCalibrationOptions& options,
                                   const ProcamProgress& progress) {
  options.check();
  StageTimings timings;
  StageTimer timer;
  const GridDecoder decoder(make_pattern(options.projector_size, options.canvas_size), options.decoder);
  std::vector<ProcamViewObservations> observations;
  std::vector<SkippedView> skipped;
  cv::Size camera_size;
  for (const ProcamViewImages& images : views) {
    ProcamViewObservations obs;
    std::string reason = observe_procam_view(images, decoder, options, obs);
    // All views come from one camera: the first usable view fixes the size.
    if (reason.empty() && !camera_size.empty() && images.white.size() != camera_size) {
      reason = "image size differs from the first view's";
    }
    if (progress) progress(obs, reason);
    if (!reason.empty()) {
      skipped.push_back({images.id, reason});
      continue;
    }
    camera_size = images.white.size();
    observations.push_back(std::move(obs));
  }
  timer.lap(timings, "observe (board + grid)");
  if (static_cast<int>(observations.size()) < options.min_views) {
    std::string message = "calibration needs at least " + std::to_string(options.min_views) + " usable views, " +
                          std::to_string(observations.size()) + " of " + std::to_string(views.size()) + " usable";
    if (!skipped.empty()) {
      message += "; skipped:";
      for (const SkippedView& s : skipped) message += " view " + std::to_string(s.id) + " (" + s.reason + ");";
      message.pop_back();
    }
    throw InvalidState(message);
  }
  ProcamCalibration result = calibrate_procam(observations, camera_size, options, std::move(skipped));
  for (const StageTiming& t : result.timings.stages) timings.add(t.stage, t.milliseconds);
  result.timings = std::move(timings);
  return result;
}

}  // namespace gridlight
