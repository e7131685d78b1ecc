#pragma once
// What the tracker says about each frame: a state and, whenever it is not plain TRACKING, why.

namespace gridlight {

enum class TrackingState {
  kInitializing,  // a map exists but no frame has been posed against it yet (after scan or reset)
  kTracking,      // pose reported, strong evidence
  kLimited,       // pose reported, but on few inliers: usable, expect jitter
  kLost,          // no pose: the evidence did not hold (after having tracked before)
};

enum class TrackingReason {
  kNone,                    // TRACKING: nothing to say
  kTooDark,                 // frame mean brightness below the limit: not worth detecting
  kTooBlurred,              // frame sharpness (Laplacian variance) below the limit
  kTooFewFeatures,          // the detector found too few keypoints
  kTooFewMatches,           // too few ratio-test matches to the map
  kTooFewInliers,           // RANSAC found no pose supported by enough matches
  kLowInlierRatio,          // a pose, but supported by too small a share of the matches
  kHighReprojectionError,   // the refined pose leaves an inlier RMS above the limit
  kImplausiblePose,         // points behind the camera, inliers bunched in a corner, ...
  kAmbiguousPose,           // near-planar support fits two poses about equally (the planar flip)
  kFewInliers,              // LIMITED: pose reported, inliers between the minimum and the good count
};

const char* to_string(TrackingState state);
const char* to_string(TrackingReason reason);

// True for the states that carry a pose.
inline bool has_pose(TrackingState state) {
  return state == TrackingState::kTracking || state == TrackingState::kLimited;
}

}  // namespace gridlight
