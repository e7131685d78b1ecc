// surf_oxford_eval: the Oxford protocol of ../shared/data/oxford/REFERENCE.md on all 6 sets x
// pairs 1-2 .. 1-6, for gridlight::Surf, cv::SIFT and cv::ORB measured in this run, beside the
// original SURF's figures parsed from REFERENCE.md, with the issue-4 bar checked per pair.
//
//   surf_oxford_eval [--hessian H] [--ours-only] [--upright] [--extended] [DATA_DIR]
//
// Exit status 0 when the bar holds on every pair where it applies, 1 otherwise.

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "gridlight/core/error.hpp"
#include "gridlight/features/evaluation.hpp"
#include "gridlight/features/surf.hpp"

namespace {

struct Detector {
  std::string name;
  cv::Ptr<cv::Feature2D> feature;
  int norm;
};

struct Features {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  cv::Size size;
};

Features run(cv::Feature2D& detector, const cv::Mat& image) {
  Features f;
  f.size = image.size();
  detector.detectAndCompute(image, cv::noArray(), f.keypoints, f.descriptors);
  return f;
}

void print_score(const gridlight::PairScore& s) {
  std::printf(" %5d %5d %5.1f %5d %5d %5.1f |", s.keypoints1, s.keypoints2, s.repeatability_percent, s.matches,
              s.correct, s.precision_percent);
}

}  // namespace

int main(int argc, char** argv) {
  std::string data_dir = GRIDLIGHT_DATA_DIR;
  gridlight::SurfOptions options;
  options.hessian_threshold = 400;
  bool ours_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--hessian" && i + 1 < argc) {
      options.hessian_threshold = std::atof(argv[++i]);
    } else if (arg == "--ours-only") {
      ours_only = true;
    } else if (arg == "--upright") {
      options.upright = true;
    } else if (arg == "--extended") {
      options.extended = true;
    } else if (!arg.empty() && arg[0] != '-') {
      data_dir = arg;
    } else {
      std::fprintf(stderr, "usage: %s [--hessian H] [--ours-only] [--upright] [--extended] [DATA_DIR]\n", argv[0]);
      return 2;
    }
  }
  const std::string oxford = data_dir + "/oxford";
  try {
    std::map<std::pair<std::string, int>, gridlight::PairScore> reference;
    for (const auto& row : gridlight::read_reference_table(oxford + "/REFERENCE.md"))
      reference[{row.set, row.image}] = row.score;

    std::vector<Detector> detectors = {{"ours", gridlight::Surf::create(options), cv::NORM_L2}};
    if (!ours_only) {
      detectors.push_back({"SIFT", cv::SIFT::create(1000), cv::NORM_L2});
      detectors.push_back({"ORB", cv::ORB::create(1000), cv::NORM_HAMMING});
    }
    std::printf("Oxford protocol (REFERENCE.md), ours = gridlight::Surf hessian %.0f%s%s\n", options.hessian_threshold,
                options.upright ? " upright" : "", options.extended ? " extended" : "");
    std::printf("columns per detector: kp1 kpN repeat%% matches correct precision%%\n");
    std::printf("| set    | pair |");
    for (const auto& d : detectors) std::printf(" %-38s |", d.name.c_str());
    std::printf(" %-38s | bar\n", "reference (original SURF)");

    int applies = 0, holds = 0;
    long ours_correct = 0, ref_correct = 0;
    for (const std::string& set : gridlight::oxford_sets()) {
      const cv::Mat img1 = cv::imread(gridlight::oxford_image_path(oxford, set, 1), cv::IMREAD_GRAYSCALE);
      if (img1.empty()) throw gridlight::FileError(gridlight::oxford_image_path(oxford, set, 1), "", "unreadable");
      std::vector<Features> first;
      for (auto& d : detectors) first.push_back(run(*d.feature, img1));
      for (int n = 2; n <= 6; ++n) {
        const std::string path = gridlight::oxford_image_path(oxford, set, n);
        const cv::Mat imgn = cv::imread(path, cv::IMREAD_GRAYSCALE);
        if (imgn.empty()) throw gridlight::FileError(path, "", "unreadable");
        const cv::Matx33d h = gridlight::read_oxford_homography(oxford, set, n);
        std::printf("| %-6s | 1-%d  |", set.c_str(), n);
        gridlight::PairScore ours;
        for (std::size_t k = 0; k < detectors.size(); ++k) {
          const Features second = run(*detectors[k].feature, imgn);
          const gridlight::PairScore s =
              gridlight::evaluate_pair(first[k].keypoints, first[k].descriptors, first[k].size, second.keypoints,
                                       second.descriptors, second.size, h, detectors[k].norm);
          if (k == 0) ours = s;
          print_score(s);
        }
        const auto it = reference.find({set, n});
        if (it == reference.end()) {
          std::printf(" %-38s | -\n", "(no reference row)");
          continue;
        }
        print_score(it->second);
        const gridlight::BarVerdict v = gridlight::check_bar(ours, it->second);
        if (!v.applies) {
          std::printf(" n/a (reference < 50 correct)\n");
          continue;
        }
        ++applies;
        holds += v.holds() ? 1 : 0;
        ours_correct += ours.correct;
        ref_correct += it->second.correct;
        std::printf(" %s (correct %.0f%% of ref, precision %+.1f)\n", v.holds() ? "holds" : "FAILS",
                    100.0 * ours.correct / it->second.correct,
                    ours.precision_percent - it->second.precision_percent);
      }
    }
    std::printf("bar holds on %d of %d pairs where it applies; correct matches %ld vs reference %ld (%.1f%%)\n", holds,
                applies, ours_correct, ref_correct, ref_correct ? 100.0 * ours_correct / ref_correct : 0.0);
    return holds == applies ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "surf_oxford_eval: %s\n", e.what());
    return 2;
  }
}
