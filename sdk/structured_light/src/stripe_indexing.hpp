#pragma once
// Stage 5 of the decoder: absolute stripe indices from colours and neighbour links.
// Internal to gridlight_structured_light.

#include <vector>

#include "grid_topology.hpp"
#include "stripe_detection.hpp"

namespace gridlight::detail {

struct CurveIndex {
  int index = -1;          // stripe index, -1 when undecoded
  bool amended = false;    // own colour disagreed with the code of its set
  float confidence = 0.0f; // 0..1
  int set_id = -1;         // connected set of stripes it was decoded with
  // The set of linked stripes it belongs to (decoded or not) and its index relative to that
  // set: the epipolar stage decodes or re-decodes whole sets at once.
  int group = -1;
  int relative = 0;
};

struct IndexingParams {
  int min_matches = 4;
  double min_agreement = 0.7;
};

struct IndexingStats {
  int sets = 0;
  int decoded_sets = 0;
  int link_conflicts = 0;  // links contradicting stronger ones (dropped)
};

// `expected_labels[k]` is the colour label of stripe k for k in 0..visible-1.
std::vector<CurveIndex> index_curves(const std::vector<StripeCurve>& curves, const std::vector<CurveLink>& links,
                                     const std::vector<int>& expected_labels, const IndexingParams& params,
                                     IndexingStats* stats = nullptr);

}  // namespace gridlight::detail
