#pragma once
// What became of every crossing candidate during one decode: for the developer tools that
// attribute missed and mislabelled nodes to a decoder stage (gridlight_sl_diagnose).
// Internal to gridlight_structured_light.

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

#include "gridlight/structured_light/grid_decoder.hpp"

namespace gridlight::detail {

enum class CandidateFate {
  kNoColumn,      // the vertical curve got no stripe index
  kNoRow,         // the horizontal curve got no stripe index
  kNoBoth,        // neither did
  kThreeArmed,    // dropped without a rig: a stripe does not continue on both sides
  kDuplicate,     // another crossing far away claimed the same (col, row)
  kEpipolar,      // too far from its epipolar line
  kKept,
};

struct CandidateTrace {
  cv::Point2d pos;
  int col = -1, row = -1;  // labels its curves got (-1: none)
  bool four_arms = true;
  double epipolar_px = -1.0;
  CandidateFate fate = CandidateFate::kKept;
};

struct DecodeTrace {
  std::vector<CandidateTrace> candidates;
};

// GridDecoder::decode, recording every candidate's fate in `trace` when given.
ScanResult decode_traced(const PatternDescriptor& pattern, const GridDecoderOptions& options,
                         const std::optional<RigCalibration>& rig, const cv::Matx33d& fundamental,
                         const cv::Mat& frame, const cv::Mat& mask, DecodeTrace* trace);
inline ScanResult decode_traced(const GridDecoder& decoder, const cv::Mat& frame, const cv::Mat& mask, DecodeTrace* trace) {
  const cv::Matx33d f = decoder.rig() ? decoder.rig()->fundamental() : cv::Matx33d::zeros();
  return decode_traced(decoder.pattern(), decoder.options(), decoder.rig(), f, frame, mask, trace);
}

}  // namespace gridlight::detail
