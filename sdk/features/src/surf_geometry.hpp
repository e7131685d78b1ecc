#pragma once
// Scale conventions shared by the orientation and descriptor stages.

#include <algorithm>
#include <cmath>

namespace gridlight::surf_detail {

// The scale s of a keypoint whose filter side is `size` pixels: the 9x9 filter corresponds to a
// Gaussian of sigma 1.2 (Bay et al. 2008, section 3.3).
inline float scale_of_size(float size) { return 1.2f * size / 9.f; }

// Side of a Haar wavelet of nominal side k * s, rounded to an even number of pixels (>= 2) so that
// it splits into two equal halves.
inline int haar_side(float nominal) { return std::max(2, 2 * static_cast<int>(std::lround(0.5f * nominal))); }

// Side of the boxes the descriptor window is resampled with: s, rounded, >= 1.
inline int patch_box_side(float s) { return std::max(1, static_cast<int>(std::lround(s))); }

}  // namespace gridlight::surf_detail
