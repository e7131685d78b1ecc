#include "gridlight/features/surf.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "descriptor.hpp"
#include "fast_hessian.hpp"
#include "gridlight/core/error.hpp"
#include "integral_image.hpp"
#include "keypoint_cap.hpp"
#include "orientation.hpp"
#include "parallel.hpp"

namespace gridlight {

struct Surf::Workspace {
  cv::Mat grey;
  surf_detail::IntegralImage integral;
  surf_detail::DetectorWorkspace detector;
  surf_detail::BoxImages boxes;
};

namespace {

// Keypoints per parallel job in the orientation and descriptor stages.
constexpr std::size_t kKeypointsPerChunk = 64;

std::string type_name(int type) { return cv::typeToString(type); }

// The 8-bit grey image the pipeline runs on; throws for types the header says are refused.
const cv::Mat& grey_input(const cv::Mat& image, cv::Mat& converted) {
  if (image.depth() != CV_8U)
    throw InvalidArgument("Surf: image must be 8-bit (CV_8U), got " + type_name(image.type()) +
                          "; convert first, e.g. img.convertTo(img8, CV_8U, 255.0 / 65535.0) for 16-bit");
  switch (image.channels()) {
    case 1:
      return image;
    case 3:
      cv::cvtColor(image, converted, cv::COLOR_BGR2GRAY);
      return converted;
    case 4:
      cv::cvtColor(image, converted, cv::COLOR_BGRA2GRAY);
      return converted;
    default:
      throw InvalidArgument("Surf: image must have 1, 3 (BGR) or 4 (BGRA) channels, got " + type_name(image.type()));
  }
}

void check_provided(const std::vector<cv::KeyPoint>& keypoints) {
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    const cv::KeyPoint& kp = keypoints[i];
    // Sizes beyond 1e5 pixels would overflow the wavelet arithmetic and describe nothing real.
    if (!std::isfinite(kp.pt.x) || !std::isfinite(kp.pt.y) || !std::isfinite(kp.size) || !(kp.size > 0.f) ||
        kp.size > 1e5f)
      throw InvalidArgument("Surf: provided keypoint " + std::to_string(i) +
                            " needs a finite position and a size in (0, 1e5], got size " + std::to_string(kp.size));
  }
}

void apply_mask(const cv::Mat& mask, std::vector<cv::KeyPoint>& keypoints) {
  auto outside = [&](const cv::KeyPoint& kp) {
    const int x = std::clamp(cvRound(kp.pt.x), 0, mask.cols - 1);
    const int y = std::clamp(cvRound(kp.pt.y), 0, mask.rows - 1);
    return mask.at<std::uint8_t>(y, x) == 0;
  };
  keypoints.erase(std::remove_if(keypoints.begin(), keypoints.end(), outside), keypoints.end());
}

}  // namespace

cv::Ptr<Surf> Surf::create(const SurfOptions& options) { return cv::makePtr<Surf>(options); }

Surf::Surf(const SurfOptions& options) : workspace_(cv::makePtr<Workspace>()) { set_options(options); }

Surf::~Surf() = default;

void Surf::set_options(const SurfOptions& options) {
  options.check();
  options_ = options;
}

void Surf::setHessianThreshold(double threshold) {
  SurfOptions o = options_;
  o.hessian_threshold = threshold;
  set_options(o);
}

void Surf::setNOctaves(int n_octaves) {
  SurfOptions o = options_;
  o.n_octaves = n_octaves;
  set_options(o);
}

void Surf::setNOctaveLayers(int n_octave_layers) {
  SurfOptions o = options_;
  o.n_octave_layers = n_octave_layers;
  set_options(o);
}

void Surf::setMaxKeypoints(int max_keypoints) {
  SurfOptions o = options_;
  o.max_keypoints = max_keypoints;
  set_options(o);
}

void Surf::setThreads(int threads) {
  SurfOptions o = options_;
  o.threads = threads;
  set_options(o);
}

void Surf::write(cv::FileStorage& fs) const {
  writeFormat(fs);
  fs << "name" << getDefaultName() << "hessianThreshold" << options_.hessian_threshold << "nOctaves"
     << options_.n_octaves << "nOctaveLayers" << options_.n_octave_layers << "extended" << options_.extended
     << "upright" << options_.upright << "maxKeypoints" << options_.max_keypoints;
}

void Surf::read(const cv::FileNode& node) {
  SurfOptions o = options_;
  if (!node["hessianThreshold"].empty()) o.hessian_threshold = static_cast<double>(node["hessianThreshold"]);
  if (!node["nOctaves"].empty()) o.n_octaves = static_cast<int>(node["nOctaves"]);
  if (!node["nOctaveLayers"].empty()) o.n_octave_layers = static_cast<int>(node["nOctaveLayers"]);
  if (!node["extended"].empty()) o.extended = static_cast<int>(node["extended"]) != 0;
  if (!node["upright"].empty()) o.upright = static_cast<int>(node["upright"]) != 0;
  if (!node["maxKeypoints"].empty()) o.max_keypoints = static_cast<int>(node["maxKeypoints"]);
  set_options(o);
}

void Surf::detectAndCompute(cv::InputArray image_in, cv::InputArray mask_in, std::vector<cv::KeyPoint>& keypoints,
                            cv::OutputArray descriptors, bool useProvidedKeypoints) {
  stats_ = SurfStats{};
  StageTimer timer;
  const bool want_descriptors = descriptors.needed();
  if (!useProvidedKeypoints) keypoints.clear();
  if (image_in.empty()) {
    // As cv::Feature2D::detect does for an empty image: nothing to find, nothing to describe.
    keypoints.clear();
    if (want_descriptors) descriptors.release();
    return;
  }
  const cv::Mat image = image_in.getMat();
  const cv::Mat& grey = grey_input(image, workspace_->grey);
  cv::Mat mask;
  if (!mask_in.empty()) {
    mask = mask_in.getMat();
    if (mask.type() != CV_8UC1 || mask.size() != grey.size())
      throw InvalidArgument("Surf: mask must be CV_8UC1 of the image size " + std::to_string(grey.cols) + "x" +
                            std::to_string(grey.rows) + ", got " + type_name(mask.type()) + " " +
                            std::to_string(mask.cols) + "x" + std::to_string(mask.rows));
  }
  if (useProvidedKeypoints) check_provided(keypoints);

  surf_detail::IntegralImage& integral = workspace_->integral;
  surf_detail::compute_integral(grey, integral);
  timer.lap(stats_.timings, "integral");

  if (!useProvidedKeypoints) {
    surf_detail::DetectorParams params;
    params.threshold = static_cast<float>(options_.hessian_threshold);
    params.n_octaves = options_.n_octaves;
    params.n_octave_layers = options_.n_octave_layers;
    params.threads = options_.threads;
    surf_detail::detect_fast_hessian(integral, params, workspace_->detector, keypoints);
    stats_.detected = keypoints.size();
    if (!mask.empty()) apply_mask(mask, keypoints);
    surf_detail::cap_keypoints(keypoints, options_.max_keypoints, grey.size());
    timer.lap(stats_.timings, "detect");
  }

  const std::size_t n = keypoints.size();
  const int n_chunks = static_cast<int>((n + kKeypointsPerChunk - 1) / kKeypointsPerChunk);
  auto chunk_range = [&](int chunk) {
    const std::size_t begin = chunk * kKeypointsPerChunk;
    return std::make_pair(begin, std::min(n, begin + kKeypointsPerChunk));
  };
  if (options_.upright) {
    for (cv::KeyPoint& kp : keypoints) kp.angle = 0.f;
  } else {
    surf_detail::parallel_chunks(n_chunks, options_.threads, [&](int chunk) {
      const auto [begin, end] = chunk_range(chunk);
      surf_detail::assign_orientations(integral, keypoints, begin, end);
    });
    timer.lap(stats_.timings, "orientation");
  }

  if (want_descriptors) {
    surf_detail::prepare_box_images(integral, keypoints, workspace_->boxes);
    descriptors.create(static_cast<int>(n), descriptorSize(), CV_32F);
    cv::Mat out = descriptors.getMat();
    surf_detail::parallel_chunks(n_chunks, options_.threads, [&](int chunk) {
      const auto [begin, end] = chunk_range(chunk);
      surf_detail::describe_keypoints(integral, keypoints, begin, end, options_.extended, options_.upright,
                                      workspace_->boxes, out);
    });
    timer.lap(stats_.timings, "describe");
  }
  stats_.keypoints = n;
}

}  // namespace gridlight
