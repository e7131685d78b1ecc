// gridlight_sl_diagnose: why visible nodes of the synthetic sweep are missed or mislabelled.
// Every ground-truth visible node is traced to the decoder stage that lost it (no crossing
// candidate near it, a curve without stripe index, a duplicate claim, the epipolar test, a wrong
// label) and binned by the conditions at its place (stripe width in the camera, brightness, near
// a depth edge or the frame border).
//
//   gridlight_sl_diagnose [SWEEP_SCENES (default 20)] [DATA_DIR] [-v]
//
// With GRIDLIGHT_SL_DUMP=DIR set, each rendered frame is written to DIR/frameK.png (K = 0 the
// default scene, 1 the head, 2 + n sweep scene n), to look at with gridlight_sl_inspect.

#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "decode_trace.hpp"
#include "gridlight/sim/scene_file.hpp"
#include "gridlight/structured_light/scanner.hpp"
#include "synthetic_scenes.hpp"
#include "synthetic_truth.hpp"

using namespace gridlight;
using detail::CandidateFate;

namespace {

const char* fate_name(CandidateFate f) {
  switch (f) {
    case CandidateFate::kNoColumn: return "no col index";
    case CandidateFate::kNoRow: return "no row index";
    case CandidateFate::kNoBoth: return "no col+row index";
    case CandidateFate::kThreeArmed: return "three-armed";
    case CandidateFate::kDuplicate: return "duplicate";
    case CandidateFate::kEpipolar: return "epipolar";
    case CandidateFate::kKept: return "kept";
  }
  return "?";
}

struct Tally {
  std::map<std::string, int> by_cause;
  void add(const std::string& c) { ++by_cause[c]; }
};

}  // namespace

int main(int argc, char** argv) {
  const int count = argc > 1 ? std::atoi(argv[1]) : 20;
  const std::string data = argc > 2 ? argv[2] : GRIDLIGHT_DATA_DIR;
  const bool verbose = argc > 3 && std::strcmp(argv[3], "-v") == 0;
  const LoadedRig rig = sim::default_rig();
  const PatternDescriptor pattern = make_pattern(rig.rig.projector.image_size);
  const cv::Mat image = render_pattern(pattern);
  const Scanner scanner(pattern, rig.rig);

  std::vector<synthetic::SweepScene> scenes;
  {
    synthetic::SweepScene d;
    d.name = "default scene";
    d.scene = sim::parse_scene(sim::default_scene_text(), "default scene", data).scene;
    d.options = synthetic::realistic(1);
    scenes.push_back(d);
  }
  scenes.push_back(synthetic::head_scene(data));
  for (synthetic::SweepScene& s : synthetic::sweep_scenes(count)) scenes.push_back(std::move(s));

  Tally total;
  std::map<std::string, std::map<std::string, int>> by_condition;  // condition -> cause -> count
  for (size_t si = 0; si < scenes.size(); ++si) {
    const synthetic::SweepScene& sw = scenes[si];
    const sim::VirtualRig vr(rig.rig, sw.scene, sw.options);
    const sim::RenderedFrame frame = vr.render(image, {}, si < 2 ? 0 : si - 2);
    const sim::GroundTruth& t = frame.truth;
    if (const char* dump = std::getenv("GRIDLIGHT_SL_DUMP"))
      cv::imwrite(std::string(dump) + "/frame" + std::to_string(si) + ".png", frame.image);
    detail::DecodeTrace trace;
    const ScanResult decoded = detail::decode_traced(scanner.decoder(), frame.image, {}, &trace);
    const ScanResult r = scanner.scan(frame.image);
    std::map<std::pair<int, int>, const GridNode*> result_at;
    for (const GridNode& n : r.nodes) result_at[{n.col, n.row}] = &n;

    const std::vector<cv::Point> where = synthetic::visible_node_pixels(t, pattern);
    Tally scene_tally;
    int visible = 0;
    for (int j = 0; j < 66; ++j)
      for (int i = 0; i < 66; ++i) {
        if (where[j * 66 + i].x < 0) continue;
        ++visible;
        const cv::Point p = where[j * 66 + i];
        std::string cause;
        int got_col = -1, got_row = -1, got_arms = 0;
        double got_epipolar = -1.0;
        auto it = result_at.find({i, j});
        if (it != result_at.end() && cv::norm(it->second->cam_px - cv::Point2d(p)) < 3.0) {
          cause = "found";
        } else {
          // Nearest candidate within 3 px.
          const detail::CandidateTrace* near = nullptr;
          double nd = 3.0;
          for (const detail::CandidateTrace& c : trace.candidates) {
            const double d = cv::norm(c.pos - cv::Point2d(p));
            if (d < nd) nd = d, near = &c;
          }
          if (near) got_col = near->col, got_row = near->row, got_epipolar = near->epipolar_px, got_arms = near->four_arms ? 4 : 3;
          if (!near) cause = "no candidate";
          else if (near->fate == CandidateFate::kKept && (near->col != i || near->row != j)) cause = "wrong label";
          else if (near->fate == CandidateFate::kKept) cause = "kept, lost later";
          else if (near->fate == CandidateFate::kEpipolar && (near->col != i || near->row != j)) cause = "epipolar (wrong label)";
          else cause = fate_name(near->fate);
          if (near && near->fate != CandidateFate::kKept && near->col >= 0 && near->row >= 0 && (near->col != i || near->row != j) &&
              near->fate != CandidateFate::kEpipolar)
            cause += " (wrong label)";
        }
        // Conditions at the node: stripe width in the camera from the projector-pixel map's
        // derivatives, brightness, distance to a depth edge and to the frame border.
        auto prj = [&](int x, int y) {
          x = std::clamp(x, 0, t.projector_px.cols - 1), y = std::clamp(y, 0, t.projector_px.rows - 1);
          return t.projector_px.at<cv::Vec2f>(y, x);
        };
        const cv::Vec2f c0 = prj(p.x, p.y), cx = prj(p.x + 1, p.y), cy = prj(p.x, p.y + 1);
        double cam_px_per_prj_x = NAN, cam_px_per_prj_y = NAN;
        if (std::isfinite(cx[0]) && std::isfinite(cy[0])) {
          // Camera pixels per projector pixel along the projector's x (vertical stripes' width)
          // and y: invert the 2x2 Jacobian d prj / d cam.
          const cv::Matx22d J(cx[0] - c0[0], cy[0] - c0[0], cx[1] - c0[1], cy[1] - c0[1]);
          const cv::Matx22d Ji = J.inv();
          cam_px_per_prj_x = std::hypot(Ji(0, 0), Ji(1, 0));
          cam_px_per_prj_y = std::hypot(Ji(0, 1), Ji(1, 1));
        }
        const double width = std::min(cam_px_per_prj_x, cam_px_per_prj_y) * 3.0;  // stripes are 3 projector px
        const cv::Vec3b px = frame.image.at<cv::Vec3b>(p.y, p.x);
        const int bright = std::max({px[0], px[1], px[2]});
        bool edge = false;
        const float z0 = t.depth.at<float>(p.y, p.x);
        for (int dy = -4; dy <= 4 && !edge; ++dy)
          for (int dx = -4; dx <= 4 && !edge; ++dx) {
            const int xx = std::clamp(p.x + dx, 0, t.depth.cols - 1), yy = std::clamp(p.y + dy, 0, t.depth.rows - 1);
            const float z = t.depth.at<float>(yy, xx);
            const cv::Vec2f q = t.projector_px.at<cv::Vec2f>(yy, xx);
            edge |= z <= 0 || std::abs(z - z0) > 0.02f * z0 || !std::isfinite(q[0]);
          }
        const bool border = p.x < 8 || p.y < 8 || p.x >= frame.image.cols - 8 || p.y >= frame.image.rows - 8;
        if (verbose && cause.rfind("duplicate", 0) == 0) {
          // Every claim of this node's label, to see which claim beat which.
          for (const detail::CandidateTrace& c : trace.candidates)
            if (c.col == got_col && c.row == got_row)
              std::printf("    claim %d,%d at (%.1f,%.1f), %d arms, fate %s\n", c.col, c.row, c.pos.x, c.pos.y, c.four_arms ? 4 : 3,
                          fate_name(c.fate));
        }
        scene_tally.add(cause);
        total.add(cause);
        const char* wbin = !std::isfinite(width) ? "width ?" : width < 1.0 ? "width <1px" : width < 1.5 ? "width 1-1.5px" : width < 2.0 ? "width 1.5-2px" : "width >=2px";
        by_condition[wbin][cause]++;
        by_condition[bright < 60 ? "bright <60" : bright < 120 ? "bright 60-120" : "bright >=120"][cause]++;
        by_condition[edge ? "near depth/shadow edge (4px)" : "interior"][cause]++;
        if (border) by_condition["frame border (8px)"][cause]++;
        if (verbose && cause != "found")
          std::printf("  %s node %d,%d at (%d,%d): %s (got %d,%d; %d arms, epipolar %.2f px), width %.2f px, bright %d%s%s\n",
                      sw.name.c_str(), i, j, p.x, p.y, cause.c_str(), got_col, got_row, got_arms, got_epipolar, width, bright,
                      edge ? ", edge" : "", border ? ", border" : "");
      }
    std::printf("%-22s visible %4d |", sw.name.c_str(), visible);
    for (const auto& [c, n] : scene_tally.by_cause) std::printf(" %s %d |", c.c_str(), n);
    std::printf("\n");
  }
  std::printf("all:");
  for (const auto& [c, n] : total.by_cause) std::printf(" %s %d |", c.c_str(), n);
  std::printf("\n");
  for (const auto& [cond, causes] : by_condition) {
    std::printf("%-30s", cond.c_str());
    for (const auto& [c, n] : causes) std::printf(" %s %d |", c.c_str(), n);
    std::printf("\n");
  }
  return 0;
}
