// gridlight features: SURF keypoints and descriptors of one image, written with cv::FileStorage.
//
//   gridlight features [--hessian H] [--octaves N] [--layers N] [--upright] [--extended] [--max N]
//                      IMAGE --out OUT.yml
//
// OUT.yml (or .xml, .json: cv::FileStorage picks the format from the name) holds `keypoints`
// (cv::write of the std::vector<cv::KeyPoint>) and `descriptors` (CV_32F, one row per keypoint),
// so cv::read gives them back in any OpenCV program.

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <exception>
#include <filesystem>
#include <cstdio>
#include <memory>
#include <string>

#include "cli_util.hpp"
#include "command_registry.hpp"
#include "gridlight/core/error.hpp"
#include "gridlight/features/surf.hpp"

namespace gridlight::cli {
namespace {

struct FeaturesArgs {
  std::string image;
  std::string out;
  SurfOptions options;
};

void write_features(const std::string& path, const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (!folder.empty() && !std::filesystem::is_directory(folder))
    throw FileError(path, "", "its folder " + folder.string() + " does not exist");
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw FileError(path, "", "cannot be opened for writing");
    cv::write(fs, "keypoints", keypoints);
    cv::write(fs, "descriptors", descriptors);
    fs.release();
  } catch (const cv::Exception& e) {
    throw FileError(path, "", std::string("cannot be written: ") + e.what());
  }
}

int run(const FeaturesArgs& args) {
  args.options.check();
  // IMREAD_UNCHANGED so that 16-bit images reach Surf and are refused with its explanation rather
  // than silently rescaled; colour images are converted to grey by Surf.
  const cv::Mat image = read_image(args.image, cv::IMREAD_UNCHANGED);
  cv::Ptr<Surf> surf = Surf::create(args.options);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  const auto start = std::chrono::steady_clock::now();
  surf->detectAndCompute(image, cv::noArray(), keypoints, descriptors);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  write_features(args.out, keypoints, descriptors);
  std::printf("%zu keypoints (%d-float descriptors) in %.2f ms [%s] -> %s\n", keypoints.size(),
              surf->descriptorSize(), ms, surf->last_stats().timings.summary().c_str(), args.out.c_str());
  return 0;
}

// CLI::NonNegativeNumber's message quotes the largest double; this one says what to type.
const CLI::Validator non_negative(
    [](std::string& text) {
      try {
        std::size_t used = 0;
        const double value = std::stod(text, &used);
        if (used == text.size() && value >= 0.0) return std::string();
      } catch (const std::exception&) {
      }
      return "expected a number >= 0, got '" + text + "'";
    },
    "NUMBER >= 0");

const Registration registration("features", [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<FeaturesArgs>();
  args->options.hessian_threshold = 400;  // the usual matching setting (SurfOptions' default is 100)
  CLI::App* sub = app.add_subcommand("features", "detect and describe SURF keypoints of one image");
  sub->add_option("IMAGE", args->image, "input image (8-bit grey or colour)")->required();
  sub->add_option("--out", args->out, "output file for keypoints and descriptors (.yml, .xml, .json)")->required();
  sub->add_option("--hessian", args->options.hessian_threshold, "Hessian determinant threshold")
      ->capture_default_str()
      ->check(non_negative);
  sub->add_option("--octaves", args->options.n_octaves, "number of octaves")->capture_default_str()->check(CLI::Range(1, 12));
  sub->add_option("--layers", args->options.n_octave_layers, "layers per octave")
      ->capture_default_str()
      ->check(CLI::Range(1, 32));
  sub->add_flag("--upright", args->options.upright, "U-SURF: no orientation (camera does not roll)");
  sub->add_flag("--extended", args->options.extended, "128-float descriptors instead of 64");
  sub->add_option("--max", args->options.max_keypoints, "keep at most N keypoints, strongest spread over the image (0: all)")
      ->capture_default_str()
      ->check(non_negative);
  return [args]() { return run(*args); };
});

}  // namespace
}  // namespace gridlight::cli
