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
// `centres` (optional, 4 hues in label order) skips the clustering and classifies against them;
// the decoder uses it for a second pass with centres learnt from the curves the code decoded.
std::vector<float> classify_curve_colours(std::vector<StripeCurve>& curves, const PatternDescriptor& pattern,
                                          bool vertical_family, const std::vector<float>* centres = nullptr);

// Hue centres (label order) learnt from decoded curves: the circular mean hue of the curves the
// code assigned to each label (whatever their own colour said). Labels seen on fewer than 2
// curves keep `fallback`'s centre.
std::vector<float> learn_centres(const std::vector<StripeCurve>& curves, const std::vector<int>& decoded_labels,
                                 bool vertical_family, const std::vector<float>& fallback);

// Hue in degrees [0, 360) of a BGR colour and its chroma (max - min channel).
float hue_degrees(const cv::Vec3f& bgr, float* chroma = nullptr);

// A curve linked across an occlusion edge carries the stripe of one surface and, past the edge,
// a stripe of another surface (index shifted along the epipolar lines); its majority colour then
// labels the crossings of both. Such a curve changes colour where the surfaces meet: it is cut
// where the class of its clean samples (nearest of `centres`, smoothed over `window` samples)
// changes between two runs of at least `min_run` samples each. Returns the number of cuts.
int split_at_colour_changes(std::vector<StripeCurve>& curves, const std::vector<float>& centres, int window = 9,
                            int min_run = 12);

}  // namespace gridlight::detail
