// gridlight_sl_evaluate: measures the decoder and the reconstruction on the real rig-a captures
// against the calibration's reference correspondences and prints one table row per view.
//
//   gridlight_sl_evaluate [DATA_DIR]

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <string>

#include "gridlight/calibration/rig_file.hpp"
#include "gridlight/structured_light/grid_decoder.hpp"
#include "rig_a_reference.hpp"

using namespace gridlight;

int main(int argc, char** argv) {
  const std::string data = argc > 1 ? argv[1] : GRIDLIGHT_DATA_DIR;
  const PatternDescriptor pattern = make_pattern({800, 600}, cropped_canvas_size({800, 600}));
  const LoadedRig loaded = load_rig(rig_a::dir(data) + "/calibration.yml");
  const std::vector<rig_a::ReferenceView> views = rig_a::load_reference(data, pattern);
  GridDecoder plain(pattern);
  GridDecoder with_rig(pattern);
  with_rig.set_rig(loaded.rig);
  const cv::Matx33d F = loaded.rig.fundamental();

  std::printf("view | ref | found<=1.5px | correct | cand | decoded(no rig) | epi<=1.5 (no rig) | decoded(rig) | amended | ms\n");
  for (const rig_a::ReferenceView& view : views) {
    const cv::Mat frame = cv::imread(rig_a::frame_path(data, view.view), cv::IMREAD_COLOR);
    const ScanResult raw = plain.decode(frame);
    const ScanResult res = with_rig.decode(frame);
    // Epipolar agreement of the decoder without the rig's help.
    std::vector<cv::Point2d> cam, prj;
    for (const GridNode& n : raw.nodes) cam.push_back(n.cam_px), prj.push_back(n.prj_px);
    const auto cu = undistort_pixels(loaded.rig.camera, cam);
    const auto pu = undistort_pixels(loaded.rig.projector, prj);
    int within = 0;
    for (size_t k = 0; k < cu.size(); ++k) within += epipolar_distance(F, cu[k], pu[k]) <= 1.5;
    const rig_a::ReferenceScore s = rig_a::score_against_reference(res, view);
    const rig_a::ReferenceScore s_raw = rig_a::score_against_reference(raw, view);
    std::printf("%02d | %3d | %3d (%.1f%%) [raw %3d] | %3d (%.1f%%) [raw %3d] | %4d | %4d | %.1f%% | %4d | %3d | %.1f\n", view.view,
                s.reference, s.found, 100.0 * s.found / std::max(1, s.reference), s_raw.found, s.correct,
                100.0 * s.correct / std::max(1, s.found), s_raw.correct, res.counts.candidates, raw.counts.decoded,
                100.0 * within / std::max<size_t>(1, cu.size()), res.counts.decoded, res.counts.amended,
                res.timings.total());
  }
  for (int view : {9, 10, 11}) {
    const cv::Mat frame = cv::imread(rig_a::frame_path(data, view), cv::IMREAD_COLOR);
    const ScanResult raw = plain.decode(frame);
    const ScanResult res = view == 11 ? raw : with_rig.decode(frame);
    std::printf("%02d | cand %d | decoded %d (no rig %d) | amended %d | %s\n", view, res.counts.candidates,
                res.counts.decoded, raw.counts.decoded, res.counts.amended, res.timings.summary().c_str());
  }
  return 0;
}
