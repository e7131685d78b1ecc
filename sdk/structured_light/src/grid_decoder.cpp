#include "gridlight/structured_light/grid_decoder.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "decode_trace.hpp"
#include "epipolar_decoding.hpp"
#include "gridlight/core/error.hpp"
#include "grid_topology.hpp"
#include "node_propagation.hpp"
#include "stripe_colours.hpp"
#include "stripe_detection.hpp"
#include "stripe_indexing.hpp"

namespace gridlight {

void GridDecoderOptions::check() const {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw InvalidArgument(std::string("GridDecoderOptions: ") + what);
  };
  require(ridge_sigma_px >= 0.5 && ridge_sigma_px <= 5.0, "ridge_sigma_px must be in [0.5, 5]");
  require(wide_ridge_sigma_px == 0.0 || (wide_ridge_sigma_px > ridge_sigma_px && wide_ridge_sigma_px <= 6.0),
          "wide_ridge_sigma_px must be 0 (off) or in (ridge_sigma_px, 6]");
  require(wide_ridge_ratio >= 1.0, "wide_ridge_ratio must be >= 1");
  require(min_ridge_strength >= 0.0, "min_ridge_strength must be >= 0");
  require(relative_ridge_strength >= 0.0 && relative_ridge_strength < 1.0, "relative_ridge_strength must be in [0, 1)");
  require(local_window_px >= 3, "local_window_px must be >= 3");
  require(ridge_anisotropy >= 0.0, "ridge_anisotropy must be >= 0");
  require(max_gap_px >= 0 && max_gap_px <= 50, "max_gap_px must be in [0, 50]");
  require(link_tolerance_px > 0.0, "link_tolerance_px must be > 0");
  require(min_stripe_samples >= 2, "min_stripe_samples must be >= 2");
  require(fit_radius_px >= 2.0, "fit_radius_px must be >= 2");
  require(max_spacing_ratio > 1.0, "max_spacing_ratio must be > 1");
  require(min_code_matches >= 3, "min_code_matches must be >= 3 (a De Bruijn window)");
  require(min_code_agreement > 0.0 && min_code_agreement <= 1.0, "min_code_agreement must be in (0, 1]");
  require(max_epipolar_px > 0.0, "max_epipolar_px must be > 0");
  require(three_arm_max_epipolar_px > 0.0, "three_arm_max_epipolar_px must be > 0");
  require(max_frame_pixels > 0, "max_frame_pixels must be > 0");
  require(min_frame_side >= 3, "min_frame_side must be >= 3");
}

GridDecoder::GridDecoder(PatternDescriptor pattern, GridDecoderOptions options)
    : pattern_(std::move(pattern)), options_(options) {
  pattern_.check();
  options_.check();
}

void GridDecoder::set_rig(const RigCalibration& rig) {
  rig.check();
  rig_ = rig;
  fundamental_ = rig.fundamental();
}

namespace {

cv::Mat to_bgr8(const cv::Mat& frame, const GridDecoderOptions& options) {
  if (frame.empty()) throw InvalidArgument("GridDecoder: empty frame");
  const long long pixels = static_cast<long long>(frame.cols) * frame.rows;
  if (pixels > options.max_frame_pixels)
    throw InvalidArgument("GridDecoder: frame " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
                          " exceeds max_frame_pixels (" + std::to_string(options.max_frame_pixels) + ")");
  if (frame.depth() != CV_8U || (frame.channels() != 3 && frame.channels() != 4))
    throw InvalidArgument("GridDecoder: frame must be 8-bit BGR (CV_8UC3) or BGRA (CV_8UC4); the colour code needs colour");
  if (frame.channels() == 4) {
    cv::Mat bgr;
    cv::cvtColor(frame, bgr, cv::COLOR_BGRA2BGR);
    return bgr;
  }
  return frame;
}

}  // namespace

ScanResult GridDecoder::decode(const cv::Mat& frame, const cv::Mat& mask) const {
  return detail::decode_traced(pattern_, options_, rig_, fundamental_, frame, mask, nullptr);
}

namespace detail {

ScanResult decode_traced(const PatternDescriptor& pattern, const GridDecoderOptions& options,
                         const std::optional<RigCalibration>& rig, const cv::Matx33d& fundamental,
                         const cv::Mat& frame_in, const cv::Mat& mask, DecodeTrace* trace) {
  StageTimer timer;
  ScanResult result;
  const cv::Mat frame = to_bgr8(frame_in, options);
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != frame.size()))
    throw InvalidArgument("GridDecoder: mask must be CV_8UC1 of the frame's size");
  if (frame.cols < options.min_frame_side || frame.rows < options.min_frame_side) {
    result.reason = "frame too small (" + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) + ")";
    return result;
  }

  detail::RidgeImages vertical_ridges, horizontal_ridges;
  // The coarse scale also fires on some print and texture edges; only with a rig does the
  // epipolar test police the labels of the extra stripes (without one, rig-a view 06 got 4 more
  // nodes tens of pixels off their epipolar lines), so it is used with a rig only.
  detail::compute_ridges(frame, mask, options.ridge_sigma_px, vertical_ridges, horizontal_ridges,
                         rig ? options.wide_ridge_sigma_px : 0.0, options.wide_ridge_ratio);
  timer.lap(result.timings, "ridges");

  detail::StripeDetectionParams sp;
  sp.min_strength = options.min_ridge_strength;
  sp.relative_strength = options.relative_ridge_strength;
  sp.local_window = options.local_window_px;
  sp.anisotropy = options.ridge_anisotropy;
  sp.max_gap = options.max_gap_px;
  sp.link_tolerance = options.link_tolerance_px;
  sp.min_samples = options.min_stripe_samples;
  int vertical_samples = 0, horizontal_samples = 0;
  std::vector<detail::StripeCurve> vcurves = detail::detect_stripes(vertical_ridges, sp, &vertical_samples);
  std::vector<detail::StripeCurve> hcurves = detail::detect_stripes(horizontal_ridges, sp, &horizontal_samples);
  result.counts.ridge_samples = vertical_samples + horizontal_samples;
  result.counts.stripes = static_cast<int>(vcurves.size() + hcurves.size());
  timer.lap(result.timings, "stripes");
  if (vcurves.empty() || hcurves.empty()) {
    result.reason = "no stripes found in both directions";
    return result;
  }

  // A curve linked across an occlusion edge (a stripe of the object continuing into one of the
  // backdrop) changes colour there; cut, its two pieces are indexed on their own surfaces. Left
  // whole, its majority colour labelled the other piece's crossings, and on sweep 14 a block of
  // 25 nodes was decoded at the shift along the epipolar lines that the lines cannot see.
  detail::split_at_colour_changes(vcurves, detail::classify_curve_colours(vcurves, pattern, true));
  detail::split_at_colour_changes(hcurves, detail::classify_curve_colours(hcurves, pattern, false));
  detail::GridTopology topo =
      detail::build_topology(vcurves, hcurves, frame.size(), options.fit_radius_px, options.max_spacing_ratio);
  result.counts.candidates = static_cast<int>(topo.crossings.size());
  timer.lap(result.timings, "crossings");
  if (topo.crossings.empty()) {
    result.reason = "no stripe crossings found";
    return result;
  }

  const std::vector<float> vcentres = detail::classify_curve_colours(vcurves, pattern, true);
  const std::vector<float> hcentres = detail::classify_curve_colours(hcurves, pattern, false);
  timer.lap(result.timings, "colours");
  if (rig && options.bridge_creases) {
    detail::BridgeParams bp;
    bp.fit_radius = options.fit_radius_px;
    detail::bridge_broken_crossings(vcurves, hcurves, frame.size(), bp, topo.crossings);
    timer.lap(result.timings, "creases");
  }

  std::vector<int> expected_cols(pattern.visible_cols), expected_rows(pattern.visible_rows);
  for (int i = 0; i < pattern.visible_cols; ++i) expected_cols[i] = pattern.vertical_label(i);
  for (int j = 0; j < pattern.visible_rows; ++j) expected_rows[j] = pattern.horizontal_label(j);
  detail::IndexingParams ip;
  ip.min_matches = options.min_code_matches;
  ip.min_agreement = options.min_code_agreement;
  std::vector<detail::CurveIndex> col_of = detail::index_curves(vcurves, topo.vertical_links, expected_cols, ip);
  std::vector<detail::CurveIndex> row_of = detail::index_curves(hcurves, topo.horizontal_links, expected_rows, ip);

  // Second pass: the curves the code decoded teach the colour classes their hues in this frame
  // (camera response, surface tint), then everything is classified and decoded again.
  auto refine = [&](std::vector<detail::StripeCurve>& curves, const std::vector<detail::CurveLink>& links,
                    const std::vector<int>& expected, const std::vector<float>& centres, bool vertical,
                    std::vector<detail::CurveIndex>& indices) {
    std::vector<int> decoded(curves.size(), -1);
    int n = 0;
    for (size_t c = 0; c < curves.size(); ++c)
      if (indices[c].index >= 0) decoded[c] = expected[indices[c].index], ++n;
    if (n < options.min_code_matches) return;
    const std::vector<float> learnt = detail::learn_centres(curves, decoded, vertical, centres);
    detail::classify_curve_colours(curves, pattern, vertical, &learnt);
    indices = detail::index_curves(curves, links, expected, ip);
  };
  refine(vcurves, topo.vertical_links, expected_cols, vcentres, true, col_of);
  refine(hcurves, topo.horizontal_links, expected_rows, hcentres, false, row_of);
  timer.lap(result.timings, "code");

  // Undistorted crossings and projector nodes, for the two rig-only stages that test labels
  // against the epipolar lines (set decoding here, node propagation below).
  std::vector<cv::Point2d> cross_u;
  cv::Mat prj_u;
  if (rig && (options.epipolar_decoding || options.node_propagation)) {
    std::vector<cv::Point2d> cam;
    cam.reserve(topo.crossings.size());
    for (const detail::Crossing& cr : topo.crossings) cam.push_back(cr.pos);
    cross_u = undistort_pixels(rig->camera, cam);
    std::vector<cv::Point2d> prj;
    prj.reserve(static_cast<size_t>(pattern.visible_rows) * pattern.visible_cols);
    for (int j = 0; j < pattern.visible_rows; ++j)
      for (int i = 0; i < pattern.visible_cols; ++i) prj.push_back(pattern.projector_pixel(i, j));
    const std::vector<cv::Point2d> prj_list = undistort_pixels(rig->projector, prj);
    prj_u.create(pattern.visible_rows, pattern.visible_cols, CV_64FC2);
    for (int j = 0; j < pattern.visible_rows; ++j)
      for (int i = 0; i < pattern.visible_cols; ++i) {
        const cv::Point2d& p = prj_list[static_cast<size_t>(j) * pattern.visible_cols + i];
        prj_u.at<cv::Vec2d>(j, i) = cv::Vec2d(p.x, p.y);
      }
  }
  if (rig && options.epipolar_decoding) {
    detail::EpipolarDecodingParams ep;
    ep.max_epipolar_px = options.max_epipolar_px;
    ep.islands = options.island_decoding;
    detail::decode_with_epipolar(vcurves, hcurves, topo.crossings, cross_u, prj_u, fundamental, expected_cols, expected_rows,
                                 ep, col_of, row_of);
    timer.lap(result.timings, "epipolar decoding");
  }

  // Nodes; a (col, row) claimed by two crossings is ambiguous and dropped.
  std::vector<GridNode> nodes;
  std::vector<int> node_candidate;  // crossing each node came from (for the trace)
  std::vector<char> node_four_arms;
  std::set<std::pair<int, int>> three_armed_keys;
  int undecoded = 0;
  if (trace) trace->candidates.assign(topo.crossings.size(), {});
  // Epipolar distances of a crease crossing's two positions for one label (rig only).
  auto bridged_is_nearer = [&](const detail::Crossing& cr, const cv::Point2d& prj_px) {
    const std::vector<cv::Point2d> cam = undistort_pixels(rig->camera, {cr.pos, *cr.bridged});
    const cv::Point2d prj = undistort_pixels(rig->projector, {prj_px}).front();
    return epipolar_distance(fundamental, cam[1], prj) < epipolar_distance(fundamental, cam[0], prj);
  };
  for (size_t k = 0; k < topo.crossings.size(); ++k) {
    const detail::Crossing& cr = topo.crossings[k];
    const detail::CurveIndex& ci = col_of[cr.v];
    const detail::CurveIndex& ri = row_of[cr.h];
    if (trace) {
      CandidateTrace& t = trace->candidates[k];
      t.pos = cr.pos, t.col = ci.index, t.row = ri.index, t.four_arms = cr.four_arms;
      t.fate = ci.index < 0 && ri.index < 0 ? CandidateFate::kNoBoth
               : ci.index < 0               ? CandidateFate::kNoColumn
               : ri.index < 0               ? CandidateFate::kNoRow
                                            : CandidateFate::kThreeArmed;
    }
    // Three-armed crossings: dropped without a rig; with one they must pass a stricter epipolar
    // test below (a genuine node at a surface border passes it, a chance pairing rarely does).
    if (ci.index < 0 || ri.index < 0 || (options.require_four_arms && !cr.four_arms && !rig)) {
      ++undecoded;
      continue;
    }
    GridNode node;
    node.cam_px = cr.pos;
    node.col = ci.index;
    node.row = ri.index;
    node.prj_px = pattern.projector_pixel(node.col, node.row);
    node.confidence = std::min(ci.confidence, ri.confidence);
    node.amended = ci.amended || ri.amended;
    bool four_arms = cr.four_arms;
    // A crease's crossing: at the middle of the break when the label's epipolar line passes
    // nearer there than at the end of the piece that found it.
    if (rig && cr.bridged && bridged_is_nearer(cr, node.prj_px)) {
      node.cam_px = *cr.bridged;
      if (trace) trace->candidates[k].pos = node.cam_px;
      four_arms = true;
    }
    if (options.require_four_arms && !four_arms) {
      node.confidence *= 0.5;
      three_armed_keys.insert({node.row, node.col});
    }
    nodes.push_back(node);
    node_candidate.push_back(static_cast<int>(k));
    node_four_arms.push_back(four_arms);
  }
  // Two claims of one (col, row) within a couple of pixels are the same crossing seen through two
  // overlapping pieces of a stripe: merged. Claims far apart contradict each other: dropped.
  int duplicates = 0;
  // Epipolar distance of each claim (rig only), to settle contradicting claims below.
  std::vector<double> node_epipolar(nodes.size(), 0.0);
  if (rig) {
    std::vector<cv::Point2d> cam, prj;
    for (const GridNode& n : nodes) cam.push_back(n.cam_px), prj.push_back(n.prj_px);
    const std::vector<cv::Point2d> cam_u = undistort_pixels(rig->camera, cam);
    const std::vector<cv::Point2d> prj_u = undistort_pixels(rig->projector, prj);
    for (size_t k = 0; k < nodes.size(); ++k) node_epipolar[k] = epipolar_distance(fundamental, cam_u[k], prj_u[k]);
  }
  std::vector<GridNode> unique;
  std::vector<std::vector<int>> unique_candidates;
  std::map<std::pair<int, int>, std::vector<int>> groups;
  for (size_t k = 0; k < nodes.size(); ++k) groups[{nodes[k].row, nodes[k].col}].push_back(static_cast<int>(k));
  auto set_fate = [&](int node, CandidateFate fate) {
    if (trace) trace->candidates[node_candidate[node]].fate = fate;
  };
  for (auto& [key, group] : groups) {
    std::vector<int> sources;
    for (int k : group) sources.push_back(node_candidate[k]), set_fate(k, CandidateFate::kKept);
    if (group.size() == 1) {
      unique.push_back(nodes[group.front()]);
      unique_candidates.push_back(sources);
      continue;
    }
    auto close_together = [&](const std::vector<int>& members) {
      cv::Point2d m(0, 0);
      for (int k : members) m += nodes[k].cam_px;
      m *= 1.0 / members.size();
      bool together = true;
      for (int k : members) together &= cv::norm(nodes[k].cam_px - m) <= 2.0;
      return together;
    };
    bool close = close_together(group);
    if (!close && rig) {
      // With a rig, claims off their epipolar lines are the wrong ones: the others stand.
      std::vector<int> on_line;
      for (int k : group) {
        const bool four_arms = !options.require_four_arms || node_four_arms[k];
        const double limit = four_arms ? options.max_epipolar_px : options.three_arm_max_epipolar_px;
        if (node_epipolar[k] <= limit) on_line.push_back(k);
        else set_fate(k, CandidateFate::kDuplicate);
      }
      if (!on_line.empty() && close_together(on_line)) {
        duplicates += static_cast<int>(group.size() - on_line.size());
        group = on_line;
        close = true;
      }
    }
    cv::Point2d mean(0, 0);
    for (int k : group) mean += nodes[k].cam_px;
    mean *= 1.0 / group.size();
    if (!close) {
      duplicates += static_cast<int>(group.size());
      for (int k : group) set_fate(k, CandidateFate::kDuplicate);
      continue;
    }
    GridNode merged = nodes[group.front()];
    merged.cam_px = mean;
    for (int k : group) merged.confidence = std::max(merged.confidence, nodes[k].confidence);
    unique.push_back(merged);
    // Only the claims merged into the node carry its label on (the ones dropped off their
    // epipolar lines are free for the node propagation below).
    sources.clear();
    for (int k : group) sources.push_back(node_candidate[k]);
    unique_candidates.push_back(sources);
  }
  timer.lap(result.timings, "nodes");

  int rejected_epipolar = 0;
  if (rig) {
    std::vector<cv::Point2d> cam, prj;
    for (const GridNode& n : unique) cam.push_back(n.cam_px), prj.push_back(n.prj_px);
    const std::vector<cv::Point2d> cam_u = undistort_pixels(rig->camera, cam);
    const std::vector<cv::Point2d> prj_u = undistort_pixels(rig->projector, prj);
    std::vector<GridNode> kept;
    std::vector<std::vector<int>> kept_candidates;
    for (size_t k = 0; k < unique.size(); ++k) {
      unique[k].epipolar_px = epipolar_distance(fundamental, cam_u[k], prj_u[k]);
      const bool three_armed = three_armed_keys.count({unique[k].row, unique[k].col}) > 0;
      const double limit = three_armed ? options.three_arm_max_epipolar_px : options.max_epipolar_px;
      if (trace)
        for (int c : unique_candidates[k]) trace->candidates[c].epipolar_px = unique[k].epipolar_px;
      if (unique[k].epipolar_px > limit) {
        ++rejected_epipolar;
        if (trace)
          for (int c : unique_candidates[k]) trace->candidates[c].fate = CandidateFate::kEpipolar;
        continue;
      }
      kept.push_back(unique[k]);
      kept_candidates.push_back(unique_candidates[k]);
    }
    unique.swap(kept);
    unique_candidates.swap(kept_candidates);
    timer.lap(result.timings, "epipolar");
  }

  int propagated = 0;  // candidates counted as rejected above that got their label here
  if (rig && options.node_propagation) {
    std::vector<int> label_col(topo.crossings.size(), -1), label_row(topo.crossings.size(), -1);
    for (size_t k = 0; k < unique.size(); ++k)
      for (int c : unique_candidates[k]) label_col[c] = unique[k].col, label_row[c] = unique[k].row;
    detail::NodePropagationParams np;
    np.max_epipolar_px = options.max_epipolar_px;
    np.three_arm_max_epipolar_px = options.require_four_arms ? options.three_arm_max_epipolar_px : options.max_epipolar_px;
    np.max_spacing_ratio = options.max_spacing_ratio;
    np.arbitrate_disagreement = options.propagation_arbitration;
    np.resolve_conflicts = options.propagation_conflicts;
    // The labels one stripe off must be clearly off the line, whatever limit the caller chose.
    np.min_alternative_px = 2.0 * options.max_epipolar_px;
    np.lone_crossings = options.lone_crossings;
    const std::vector<detail::PropagatedLabel> added =
        detail::propagate_labels(vcurves, hcurves, topo.crossings, cross_u, prj_u, fundamental, expected_cols, expected_rows,
                                 np, label_col, label_row);
    for (const detail::PropagatedLabel& p : added) {
      GridNode node;
      node.cam_px = topo.crossings[p.crossing].pos;
      node.col = p.col;
      node.row = p.row;
      node.prj_px = pattern.projector_pixel(p.col, p.row);
      // Not read from its own stripes' code: half the confidence of a coded node at best; a lone
      // crossing's label (no neighbour proposed it) the lowest, as a stripe node's.
      node.confidence = p.support > 0 ? 0.125 * p.support : 0.1;
      node.amended = true;
      node.epipolar_px = p.epipolar_px;
      unique.push_back(node);
      if (trace) {
        CandidateTrace& t = trace->candidates[p.crossing];
        t.col = p.col, t.row = p.row, t.epipolar_px = p.epipolar_px, t.fate = CandidateFate::kKept;
      }
    }
    propagated = static_cast<int>(added.size());
    timer.lap(result.timings, "propagation");

    // Labels now known along whole stripes: nodes where the other family's stripe is missing.
    detail::StripeNodeParams sn;
    sn.max_epipolar_px = options.max_epipolar_px;
    const std::vector<detail::StripeNode> more =
        detail::nodes_on_labelled_stripes(vcurves, hcurves, topo.crossings, label_col, label_row, rig->camera, prj_u,
                                          fundamental, frame.size(), sn);
    for (const detail::StripeNode& m : more) {
      GridNode node;
      node.cam_px = m.cam_px;
      node.col = m.col;
      node.row = m.row;
      node.prj_px = pattern.projector_pixel(m.col, m.row);
      // One stripe and the epipolar line, no crossing of its own: the lowest confidence.
      node.confidence = 0.1;
      node.amended = true;
      node.epipolar_px = m.epipolar_px;
      unique.push_back(node);
    }
    timer.lap(result.timings, "stripe nodes");
  }

  std::sort(unique.begin(), unique.end(),
            [](const GridNode& a, const GridNode& b) { return a.row != b.row ? a.row < b.row : a.col < b.col; });
  result.nodes = std::move(unique);
  result.counts.decoded = static_cast<int>(result.nodes.size());
  result.counts.amended = static_cast<int>(std::count_if(result.nodes.begin(), result.nodes.end(),
                                                         [](const GridNode& n) { return n.amended; }));
  result.counts.rejected_epipolar = rejected_epipolar;
  result.counts.rejected = std::max(0, undecoded + duplicates + rejected_epipolar - propagated);
  if (result.nodes.empty()) result.reason = "no grid node could be decoded (pattern absent, unreadable or not this pattern)";
  return result;
}

}  // namespace detail

}  // namespace gridlight
