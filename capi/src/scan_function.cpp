#include "scan_function.hpp"

#include <memory>

#include "gridlight/structured_light/scanner.hpp"

namespace gridlight::capi {

ScanFunction make_scan_function(const RigCalibration& rig, cv::Size canvas) {
  auto scanner = std::make_shared<Scanner>(make_pattern(rig.projector.image_size, canvas), rig);
  return [scanner](const cv::Mat& frame) { return scanner->scan(frame); };
}

}  // namespace gridlight::capi
