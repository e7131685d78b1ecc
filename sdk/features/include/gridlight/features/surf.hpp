#pragma once
// SURF: Speeded-Up Robust Features (Bay, Ess, Tuytelaars, Van Gool, CVIU 110(3), 2008), written
// for Gridlight from the paper. Debian's OpenCV has no xfeatures2d::SURF; gridlight::Surf takes its
// place and is a cv::Feature2D, so any OpenCV code (matchers, drawKeypoints, FileStorage) can use it.
//
//   auto surf = gridlight::Surf::create({.hessian_threshold = 400});
//   std::vector<cv::KeyPoint> keypoints;
//   cv::Mat descriptors;                       // CV_32F, one row of 64 (or 128) floats per keypoint
//   surf->detectAndCompute(grey, cv::noArray(), keypoints, descriptors);
//   cv::BFMatcher matcher(surf->defaultNorm());
//
// What it does (docs/features.md has the details and the measured quality and speed):
// - Detector (Fast-Hessian): determinant of the box-filter Hessian, Dxx*Dyy - (0.9*Dxy)^2, each
//   response normalised by the filter area, on the integral image. Octave o has filters of side
//   (9 + 6*l) * 2^o for l = 0 .. n_octave_layers + 1, sampled every 2^o pixels; maxima are looked
//   for in the inner layers (3x3x3 non-maximum suppression above hessian_threshold) and refined to
//   sub-pixel position and sub-layer scale by fitting a 3D quadratic.
// - Orientation: Haar responses (side 4s) at step s inside a radius-6s disc, Gaussian weighted
//   (sigma 2.5s); the longest sum over a sliding 60-degree window gives the angle.
// - Descriptor: a 20s square on that orientation, 4x4 sub-regions of 5x5 samples of Haar responses
//   (side 2s), Gaussian weighted (sigma 4.5s), (sum dx, sum dy, sum |dx|, sum |dy|) per sub-region,
//   normalised to unit length; extended mode splits the sums by the sign of the other response.
//   All wavelets are taken at sub-pixel positions. Where this departs from the paper (the two
//   sigmas, sub-pixel sampling, the fit's offset limits) and why is in docs/features.md.
//
// Keypoints as OpenCV users know them from xfeatures2d::SURF: pt in pixels (pixel centres at
// integer coordinates), size = filter side in pixels (scale s = 1.2 * size / 9), angle in degrees
// in [0, 360) measured in image coordinates (y down; 0 in upright mode), response = Hessian
// determinant, octave = octave index, class_id = sign of the Laplacian Dxx + Dyy (+1: a dark blob on
// a brighter background, -1: a bright blob); keypoints of opposite class_id should not be matched.
//
// Input: 8-bit images. One channel is used as is; 3- and 4-channel (BGR, BGRA) images are
// converted to grey first (cv::COLOR_BGR2GRAY / BGRA2GRAY). Any other depth (16-bit, float) is
// refused with gridlight::InvalidArgument, since hessian_threshold is defined on the 0..255 range:
// convert first, e.g. img16.convertTo(img8, CV_8U, 255.0 / 65535.0). An empty image gives no
// keypoints (as cv::Feature2D::detect does); images smaller than the first filter (9x9) give none.
// The optional mask (CV_8UC1, image size) keeps keypoints whose centre lies on a non-zero pixel.
//
// Results are deterministic: the same image and options give bit-identical keypoints and
// descriptors for any `threads` value. One Surf object must not be used by two threads at the same
// time (it keeps its buffers and last_stats() between calls); create one per thread.

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <cstddef>
#include <vector>

#include "gridlight/core/stage_timer.hpp"

namespace gridlight {

struct SurfOptions {
  // Keep maxima whose Hessian determinant (area-normalised, 0..255 image) is above this. 100 is
  // xfeatures2d::SURF::create()'s default, so code ported from OpenCV behaves the same; 300-500 is
  // the usual choice for matching (the Oxford figures in docs/features.md use 400).
  double hessian_threshold = 100.0;
  // Number of octaves (each doubles the filter sizes and the sampling step), >= 1.
  int n_octaves = 4;
  // Layers per octave in which maxima are searched, >= 1 (the octave computes this + 2).
  int n_octave_layers = 3;
  // 128-float descriptors instead of 64.
  bool extended = false;
  // U-SURF: skip orientation (angle 0); faster, but only for cameras that do not roll.
  bool upright = false;
  // 0 = no cap. Otherwise keep at most this many keypoints: the strongest, spread over the image
  // (a grid of cells each keeps its strongest share, the rest goes to the strongest overall).
  int max_keypoints = 0;
  // Worker threads for detection and description, >= 1. Results do not depend on it.
  int threads = 1;

  // Throws gridlight::InvalidArgument naming the first field out of range.
  void check() const;
};

// Counts and per-stage times of the last detect/compute/detectAndCompute call.
struct SurfStats {
  // Stages "integral", "detect", "orientation", "describe" (those that ran), in milliseconds.
  StageTimings timings;
  // Maxima above the threshold that survived interpolation (before mask and cap).
  std::size_t detected = 0;
  // Keypoints returned.
  std::size_t keypoints = 0;
};

class Surf : public cv::Feature2D {
 public:
  // Throws gridlight::InvalidArgument if options.check() fails.
  static cv::Ptr<Surf> create(const SurfOptions& options = {});
  explicit Surf(const SurfOptions& options = {});
  ~Surf() override;

  // useProvidedKeypoints = true: describes the given keypoints at their pt and size; the angle is
  // recomputed (set to 0 in upright mode), as xfeatures2d::SURF did. Throws
  // gridlight::InvalidArgument for unsupported image types (see the top of this header).
  void detectAndCompute(cv::InputArray image, cv::InputArray mask, std::vector<cv::KeyPoint>& keypoints,
                        cv::OutputArray descriptors, bool useProvidedKeypoints = false) override;

  int descriptorSize() const override { return options_.extended ? 128 : 64; }
  int descriptorType() const override { return CV_32F; }
  int defaultNorm() const override { return cv::NORM_L2; }
  cv::String getDefaultName() const override { return "Gridlight.SURF"; }
  bool empty() const override { return false; }
  void write(cv::FileStorage& fs) const override;
  void read(const cv::FileNode& node) override;

  // The xfeatures2d::SURF accessors. Setters validate like SurfOptions::check().
  void setHessianThreshold(double threshold);
  double getHessianThreshold() const { return options_.hessian_threshold; }
  void setNOctaves(int n_octaves);
  int getNOctaves() const { return options_.n_octaves; }
  void setNOctaveLayers(int n_octave_layers);
  int getNOctaveLayers() const { return options_.n_octave_layers; }
  void setExtended(bool extended) { options_.extended = extended; }
  bool getExtended() const { return options_.extended; }
  void setUpright(bool upright) { options_.upright = upright; }
  bool getUpright() const { return options_.upright; }
  void setMaxKeypoints(int max_keypoints);
  int getMaxKeypoints() const { return options_.max_keypoints; }
  void setThreads(int threads);
  int getThreads() const { return options_.threads; }

  const SurfOptions& options() const { return options_; }
  const SurfStats& last_stats() const { return stats_; }

 private:
  void set_options(const SurfOptions& options);

  SurfOptions options_;
  SurfStats stats_;
  // Buffers reused across calls so a video loop does not allocate per frame.
  struct Workspace;
  cv::Ptr<Workspace> workspace_;
};

// The descriptors the same keypoints would have with their angles turned by quarter_turns x 90
// degrees (the direction keypoint angles grow): the 4x4 grid of sub-regions turns with the
// keypoint's frame and the Haar responses swap axes, so each row is a signed permutation of
// itself, computed without the image. For matching corners of 4-fold symmetric patterns
// (checkerboards), whose orientation is ambiguous by quarter turns: the frame's keypoint may have
// taken another of the four. `descriptors`: CV_32F rows of 64 or 128 floats (extended), as Surf
// gives them; anything else throws gridlight::InvalidArgument.
cv::Mat turn_surf_descriptors(const cv::Mat& descriptors, int quarter_turns);

}  // namespace gridlight
