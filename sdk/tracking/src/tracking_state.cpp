#include "gridlight/tracking/tracking_state.hpp"

namespace gridlight {

const char* to_string(TrackingState state) {
  switch (state) {
    case TrackingState::kInitializing: return "INITIALIZING";
    case TrackingState::kTracking: return "TRACKING";
    case TrackingState::kLimited: return "LIMITED";
    case TrackingState::kLost: return "LOST";
  }
  return "?";
}

const char* to_string(TrackingReason reason) {
  switch (reason) {
    case TrackingReason::kNone: return "";
    case TrackingReason::kTooDark: return "image too dark";
    case TrackingReason::kTooBlurred: return "image too blurred";
    case TrackingReason::kTooFewFeatures: return "too few features";
    case TrackingReason::kTooFewMatches: return "too few matches";
    case TrackingReason::kTooFewInliers: return "too few inliers";
    case TrackingReason::kLowInlierRatio: return "low inlier ratio";
    case TrackingReason::kHighReprojectionError: return "high reprojection error";
    case TrackingReason::kImplausiblePose: return "implausible pose";
    case TrackingReason::kAmbiguousPose: return "ambiguous pose";
    case TrackingReason::kFewInliers: return "few inliers";
  }
  return "?";
}

}  // namespace gridlight
