#include "gridlight/structured_light/scanner.hpp"

namespace gridlight {

Scanner::Scanner(PatternDescriptor pattern, std::optional<RigCalibration> rig, ScanOptions options)
    : decoder_(std::move(pattern), options.decoder), rig_(std::move(rig)), options_(options) {
  options_.check();
  if (rig_) decoder_.set_rig(*rig_);
}

ScanResult Scanner::scan(const cv::Mat& frame, const cv::Mat& mask) const {
  ScanResult result = decoder_.decode(frame, mask);
  if (rig_ && !result.nodes.empty()) reconstruct(*rig_, options_.reconstruction, result);
  return result;
}

}  // namespace gridlight
