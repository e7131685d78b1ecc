#pragma once
// Stage 4 of the decoder: colour labels of stripe curves, calibrated from the frame itself.
// Internal to gridlight_structured_light.

#include <vector>

#include "gridlight/structured_light/pattern.hpp"
#include "stripe_detection.hpp"

namespace gridlight::detail {

// Labels every curve of one family (vertical: labels 2,4,6,8; horizontal: 1,3,5,7). The four
// nominal hues of the family (from the descriptor's colours) seed a k-means on the hue circle over
// the frame's curves, so the class centres follow the camera's actual colour response; then every
// clean sample votes for its nearest centre and the curve takes the majority (label_votes = share).
// Curves with too little colour (chroma) stay at label -1. Returns the calibrated hues (degrees).
std::vector<float> classify_curve_colours(std::vector<StripeCurve>& curves, const PatternDescriptor& pattern,
                                          bool vertical_family);

// Hue in degrees [0, 360) of a BGR colour and its chroma (max - min channel).
float hue_degrees(const cv::Vec3f& bgr, float* chroma = nullptr);

}  // namespace gridlight::detail
