// gridlight_sl_inspect: developer view of the decoder's intermediate stages for one frame
// (stripe curves coloured by their classified label, crossings, per-family statistics).
//
//   gridlight_sl_inspect FRAME.png OUT.png

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <map>

#include "grid_topology.hpp"
#include "gridlight/structured_light/pattern.hpp"
#include "stripe_colours.hpp"
#include "stripe_detection.hpp"
#include "stripe_indexing.hpp"

using namespace gridlight;
using namespace gridlight::detail;

int main(int argc, char** argv) {
  if (argc < 3) return 2;
  const cv::Mat frame = cv::imread(argv[1], cv::IMREAD_COLOR);
  // Optional: projector W H (dense); default the rig-a cropped 800x600 pattern.
  const PatternDescriptor pattern = argc >= 5 ? make_pattern({std::atoi(argv[3]), std::atoi(argv[4])})
                                              : make_pattern({800, 600}, cropped_canvas_size({800, 600}));
  RidgeImages v, h;
  // Both scales, as the decoder uses them with a rig.
  compute_ridges(frame, {}, 1.0, v, h, 2.0, 1.8);
  StripeDetectionParams sp;
  int nv = 0, nh = 0;
  auto vc = detect_stripes(v, sp, &nv);
  auto hc = detect_stripes(h, sp, &nh);
  auto topo = build_topology(vc, hc, frame.size(), 6.0, 1.5);
  auto vh = classify_curve_colours(vc, pattern, true);
  auto hh = classify_curve_colours(hc, pattern, false);
  std::printf("samples v %d h %d, curves v %zu h %zu, crossings %zu, links v %zu h %zu\n", nv, nh, vc.size(), hc.size(),
              topo.crossings.size(), topo.vertical_links.size(), topo.horizontal_links.size());
  std::printf("v hues %.0f %.0f %.0f %.0f | h hues %.0f %.0f %.0f %.0f\n", vh[0], vh[1], vh[2], vh[3], hh[0], hh[1], hh[2], hh[3]);
  std::vector<int> ec(pattern.visible_cols), er(pattern.visible_rows);
  for (int i = 0; i < pattern.visible_cols; ++i) ec[i] = pattern.vertical_label(i);
  for (int j = 0; j < pattern.visible_rows; ++j) er[j] = pattern.horizontal_label(j);
  IndexingStats vs, hs;
  auto vi = index_curves(vc, topo.vertical_links, ec, {}, &vs);
  auto hi = index_curves(hc, topo.horizontal_links, er, {}, &hs);
  std::printf("v sets %d decoded %d conflicts %d | h sets %d decoded %d conflicts %d\n", vs.sets, vs.decoded_sets,
              vs.link_conflicts, hs.sets, hs.decoded_sets, hs.link_conflicts);
  // Vertical sets: order the curves by their mean x and print labels with the links.
  {
    std::vector<std::pair<float, int>> order;
    for (size_t k = 0; k < vc.size(); ++k) order.push_back({vc[k].samples[vc[k].samples.size() / 2].across, (int)k});
    std::sort(order.begin(), order.end());
    for (auto [x, k] : order)
      std::printf("v curve %d x %.0f bgr %.0f %.0f %.0f hue %.0f y %.0f-%.0f n %zu label %d (%.2f) idx %d\n", k, x, vc[k].mean_colour[0], vc[k].mean_colour[1], vc[k].mean_colour[2], hue_degrees(vc[k].mean_colour), vc[k].samples.front().along,
                  vc[k].samples.back().along, vc[k].samples.size(), vc[k].label, vc[k].label_votes, vi[k].index);
    for (auto& l : topo.vertical_links) std::printf("vlink %d->%d w %d\n", l.a, l.b, l.weight);
  }
  cv::Mat out = frame * 0.4;
  cv::resize(out, out, frame.size() * 2, 0, 0, cv::INTER_NEAREST);
  for (size_t k = 0; k < vc.size(); ++k) {
    const cv::Vec3b c = vc[k].label > 0 ? pattern.label_bgr(vc[k].label) : cv::Vec3b(128, 128, 128);
    for (const auto& s : vc[k].samples) cv::circle(out, cv::Point2f(s.across * 2, s.along * 2), 1, cv::Scalar(c), -1);
    const auto& s = vc[k].samples[vc[k].samples.size() / 2];
    char txt[32];
    std::snprintf(txt, sizeof(txt), "%d", vi[k].index);
    cv::putText(out, txt, cv::Point2f(s.across * 2 + 2, s.along * 2), cv::FONT_HERSHEY_PLAIN, 0.7, cv::Scalar(255, 255, 255));
  }
  for (size_t k = 0; k < hc.size(); ++k) {
    const cv::Vec3b c = hc[k].label > 0 ? pattern.label_bgr(hc[k].label) : cv::Vec3b(128, 128, 128);
    for (const auto& s : hc[k].samples) cv::circle(out, cv::Point2f(s.along * 2, s.across * 2), 1, cv::Scalar(c), -1);
    const auto& s = hc[k].samples[hc[k].samples.size() / 2];
    char txt[32];
    std::snprintf(txt, sizeof(txt), "%d", hi[k].index);
    cv::putText(out, txt, cv::Point2f(s.along * 2, s.across * 2 - 2), cv::FONT_HERSHEY_PLAIN, 0.7, cv::Scalar(200, 200, 255));
  }
  int no_col = 0, no_row = 0, both = 0;
  for (const auto& cr : topo.crossings) {
    const bool c = vi[cr.v].index >= 0, r = hi[cr.h].index >= 0;
    no_col += !c && r, no_row += c && !r, both += !c && !r;
    cv::circle(out, cr.pos * 2, 3, c && r ? cv::Scalar(255, 255, 255) : (c ? cv::Scalar(0, 0, 255) : cv::Scalar(255, 0, 0)), c && r ? 1 : 2);
  }
  std::printf("crossings without col %d, without row %d, without both %d\n", no_col, no_row, both);
  std::map<std::pair<int, int>, std::vector<int>> claims;
  for (size_t k = 0; k < topo.crossings.size(); ++k) {
    const auto& cr = topo.crossings[k];
    if (vi[cr.v].index >= 0 && hi[cr.h].index >= 0) claims[{vi[cr.v].index, hi[cr.h].index}].push_back((int)k);
  }
  int dup = 0;
  for (auto& [key, list] : claims)
    if (list.size() > 1) {
      dup += (int)list.size();
      if (dup < 30)
        for (int k : list)
          std::printf("dup (%d,%d): crossing %d at %.1f %.1f v %d h %d\n", key.first, key.second, k, topo.crossings[k].pos.x,
                      topo.crossings[k].pos.y, topo.crossings[k].v, topo.crossings[k].h);
    }
  std::printf("duplicate-claimed crossings %d\n", dup);
  cv::imwrite(argv[2], out);
  // Label histogram per family and a colour dump.
  std::map<int, int> hv, hhh;
  for (auto& c : vc) ++hv[c.label];
  for (auto& c : hc) ++hhh[c.label];
  for (auto [l, n] : hv) std::printf("v label %d: %d\n", l, n);
  for (auto [l, n] : hhh) std::printf("h label %d: %d\n", l, n);
  return 0;
}
