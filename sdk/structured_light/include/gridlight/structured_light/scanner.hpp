#pragma once
// Scanner: the whole one-shot scan, decode (GridDecoder) then, with a rig, reconstruct.

#include <opencv2/core.hpp>

#include <optional>

#include "gridlight/geometry/rig.hpp"
#include "gridlight/structured_light/grid_decoder.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "gridlight/structured_light/reconstruction.hpp"
#include "gridlight/structured_light/scan_result.hpp"

namespace gridlight {

struct ScanOptions {
  GridDecoderOptions decoder;
  ReconstructionOptions reconstruction;
  void check() const {
    decoder.check();
    reconstruction.check();
  }
};

class Scanner {
 public:
  // Without a rig the scan stops after decoding (nodes with labels, no 3D).
  Scanner(PatternDescriptor pattern, std::optional<RigCalibration> rig, ScanOptions options = {});

  // Throws InvalidArgument for an unusable frame (see GridDecoder::decode); otherwise returns a
  // result, empty with a reason when nothing could be decoded.
  ScanResult scan(const cv::Mat& frame, const cv::Mat& mask = {}) const;

  const GridDecoder& decoder() const { return decoder_; }
  const std::optional<RigCalibration>& rig() const { return rig_; }

 private:
  GridDecoder decoder_;
  std::optional<RigCalibration> rig_;
  ScanOptions options_;
};

}  // namespace gridlight
