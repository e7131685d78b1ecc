// The scan on virtual-rig frames (default thesis rig, ~1 m) against ground truth.
// Bars of issue 3 that hold today are asserted as such (the default scene's 97% found among them);
// where a figure is short of its bar (the textured head, single scenes of the sweep) it is asserted
// at the level reached (see docs/structured_light.md).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "gridlight/sim/scene_file.hpp"
#include "gridlight/structured_light/scanner.hpp"
#include "synthetic_scenes.hpp"
#include "synthetic_truth.hpp"

namespace gridlight {
namespace {

TEST(SyntheticTest, DefaultSceneAndASphere) {
  const LoadedRig rig = sim::default_rig();
  const PatternDescriptor pattern = make_pattern(rig.rig.projector.image_size);
  const cv::Mat image = render_pattern(pattern);
  const Scanner scanner(pattern, rig.rig);

  std::vector<sim::Scene> scenes;
  scenes.push_back(sim::parse_scene(sim::default_scene_text(), "default scene", GRIDLIGHT_DATA_DIR).scene);
  sim::Scene ball;
  sim::SceneObject back;
  back.name = "backdrop";
  back.mesh = sim::make_plane(900, 700, 8, 8);
  back.world_from_object = RigidTransform::from_rodrigues({0.1, -0.2, 0}, {0, 0, 1150});
  back.albedo = {0.7f, 0.75f, 0.8f};
  ball.objects.push_back(back);
  sim::SceneObject sphere;
  sphere.name = "sphere";
  sphere.mesh = sim::make_sphere(90.0f);
  sphere.world_from_object = RigidTransform::from_rodrigues({0, 0, 0}, {10, 120, 980});
  sphere.albedo = {0.8f, 0.8f, 0.8f};
  ball.objects.push_back(sphere);
  scenes.push_back(ball);

  for (size_t k = 0; k < scenes.size(); ++k) {
    const sim::VirtualRig vr(rig.rig, scenes[k], synthetic::realistic(1));
    const sim::RenderedFrame frame = vr.render(image, {}, k);
    const ScanResult result = scanner.scan(frame.image);
    const synthetic::TruthScore s = synthetic::score(result, frame, pattern);
    std::printf("scene %zu: visible %d, decoded %d, correct %d, visible found %d\n", k, s.visible, s.decoded, s.correct,
                s.visible_decoded);
    ASSERT_GT(s.visible, 200) << "scene " << k;
    EXPECT_GE(s.correct, 0.99 * s.decoded) << "scene " << k;  // 99.5% over the 20-scene sweep (docs)
    EXPECT_GE(s.visible_decoded, 0.93 * s.visible) << "scene " << k;  // measured 95.9% and 97.4% (GCC)
    EXPECT_LE(s.median_error_mm, 0.5) << "scene " << k;
    EXPECT_GT(s.median_depth_mm, 900.0) << "scene " << k;
  }
}

// The default scene's frame scored with a decoder stage turned off (`off`) and with the defaults.
struct StageEffect {
  synthetic::TruthScore off, on;
};
StageEffect default_scene_without(void (*turn_off)(GridDecoderOptions&), const char* stage) {
  const LoadedRig rig = sim::default_rig();
  const PatternDescriptor pattern = make_pattern(rig.rig.projector.image_size);
  const cv::Mat image = render_pattern(pattern);
  const sim::Scene scene = sim::parse_scene(sim::default_scene_text(), "default scene", GRIDLIGHT_DATA_DIR).scene;
  const sim::VirtualRig vr(rig.rig, scene, synthetic::realistic(1));
  const sim::RenderedFrame frame = vr.render(image, {}, 0);
  ScanOptions without;
  turn_off(without.decoder);
  StageEffect e;
  e.off = synthetic::score(Scanner(pattern, rig.rig, without).scan(frame.image), frame, pattern);
  e.on = synthetic::score(Scanner(pattern, rig.rig).scan(frame.image), frame, pattern);
  std::printf("%s off: %d found, %d wrong; on: %d found, %d wrong (of %d visible)\n", stage, e.off.visible_decoded,
              e.off.decoded - e.off.correct, e.on.visible_decoded, e.on.decoded - e.on.correct, e.on.visible);
  return e;
}

// The default scene leaves an island of stripes on the bunny's flank that neither the colour
// code (too few stripes) nor the family-wise epipolar decoding (no decoded partner) can label;
// decoding it jointly through its crossings' epipolar lines recovers it without a wrong label.
TEST(SyntheticTest, IslandDecodingLabelsTheDefaultSceneIsland) {
  const StageEffect e = default_scene_without([](GridDecoderOptions& o) { o.island_decoding = false; }, "islands");
  // Measured: 315 -> 322 found of 338 (GCC Release; 316 -> 325 with the propagation's arbitration
  // and conflict rule), the same wrong labels. Since the lone crossings, which without the islands
  // label some of the island's crossings themselves, 325 -> 329 (318 -> 327 with them off).
  EXPECT_GE(e.on.visible_decoded, e.off.visible_decoded + 4);
  EXPECT_LE(e.on.decoded - e.on.correct, e.off.decoded - e.off.correct);
}

// At the default scene's bunny/backdrop edges a crossing's neighbour on the other surface proposes
// that surface's label; two neighbours on the crossing's own surface outvote it when its label
// lies off the epipolar line.
TEST(SyntheticTest, PropagationArbitratesAnOutvotedNeighbourByTheEpipolarLine) {
  const StageEffect e =
      default_scene_without([](GridDecoderOptions& o) { o.propagation_arbitration = false; }, "arbitration");
  // Measured: 322 -> 324 found of 338 (GCC Release; 323 -> 325 with the conflict rule), the same
  // wrong labels.
  EXPECT_GE(e.on.visible_decoded, e.off.visible_decoded + 2);
  EXPECT_LE(e.on.decoded - e.on.correct, e.off.decoded - e.off.correct);
}

// A projector node on an occluding edge lights both surfaces: the default scene's node (31,5)
// shows on the bunny's rim and on the backdrop 150 px away, each piece with two neighbours that
// agree and its stripes' colours. Both used to propose the label and neither was taken.
TEST(SyntheticTest, PropagationGivesAContestedLabelToOneOfItsClaims) {
  const StageEffect e =
      default_scene_without([](GridDecoderOptions& o) { o.propagation_conflicts = false; }, "conflicts");
  // Measured: 324 -> 325 found of 338 (GCC Release), the same wrong labels.
  EXPECT_GE(e.on.visible_decoded, e.off.visible_decoded + 1);
  EXPECT_LE(e.on.decoded - e.on.correct, e.off.decoded - e.off.correct);
}

// Where the bunny's surface folds, both stripes of a node step sideways at it (nodes 29,5 and
// 29,8): the crossing was found at the end of one piece, 3.7-3.9 px from the node, 0.9-1.6 px off
// its epipolar line, and the three-armed limit refused it. Placed in the middle of the break, it
// is a node.
TEST(SyntheticTest, ACreaseCrossingIsPlacedInTheMiddleOfItsBreak) {
  const StageEffect e = default_scene_without([](GridDecoderOptions& o) { o.bridge_creases = false; }, "creases");
  // Measured: 325 -> 327 found of 338 (GCC Release, before the lone crossings: 327 -> 329 with
  // them), the same wrong labels.
  EXPECT_GE(e.on.visible_decoded, e.off.visible_decoded + 2);
  EXPECT_LE(e.on.decoded - e.on.correct, e.off.decoded - e.off.correct);
}

// The bunny's ear carries nodes 27,1 and 27,2 on stripes that no code decoded and no labelled
// neighbour reaches (27,1's row stripe is joined to a stub of row 5 on the body, and the joined
// curve's one index fits neither). Of the labels 27,1's stripe colours allow, one lies near its
// epipolar line (0.02 px), and propagation carries it on to 27,2.
TEST(SyntheticTest, ALoneCrossingTakesTheOnlyLabelNearItsLine) {
  const StageEffect e = default_scene_without([](GridDecoderOptions& o) { o.lone_crossings = false; }, "lone crossings");
  // Measured: 327 -> 329 found of 338 (GCC Release), the same wrong labels.
  EXPECT_GE(e.on.visible_decoded, e.off.visible_decoded + 2);
  EXPECT_LE(e.on.decoded - e.on.correct, e.off.decoded - e.off.correct);
}

// Issue 3's bars on the default scene: 97% of the visible nodes found, 99.5% of the decoded ones
// right. Measured 329 of 338 (97.3%), 334 of 335 right (the other on an unlit pixel at a shadow
// edge, 32,7, neither right nor wrong in the ground truth).
TEST(SyntheticTest, TheDefaultSceneMeetsTheFoundAndCorrectBars) {
  const StageEffect e = default_scene_without([](GridDecoderOptions&) {}, "nothing");
  EXPECT_GE(e.on.visible_decoded, 0.97 * e.on.visible);
  EXPECT_GE(e.on.correct, 0.995 * e.on.decoded);
  EXPECT_TRUE(e.on.wrong.empty());
}

// The first 8 scenes of gridlight_sl_synthetic's sweep (sphere/box/cylinder at random poses,
// albedo, ambient light, noise and blur), pooled: the figure the 97% bar is about, pinned at the
// bar (docs/structured_light.md: 97.5% over all 20; the default scene, 96.2%, misses it).
TEST(SyntheticTest, SweepScenesPooled) {
  const LoadedRig rig = sim::default_rig();
  const PatternDescriptor pattern = make_pattern(rig.rig.projector.image_size);
  const cv::Mat image = render_pattern(pattern);
  const Scanner scanner(pattern, rig.rig);
  const std::vector<synthetic::SweepScene> scenes = synthetic::sweep_scenes(8);
  int visible = 0, found = 0, decoded = 0, correct = 0, on_border = 0, wrong_on_border = 0;
  for (size_t k = 0; k < scenes.size(); ++k) {
    const sim::VirtualRig vr(rig.rig, scenes[k].scene, scenes[k].options);
    const sim::RenderedFrame frame = vr.render(image, {}, k);
    const ScanResult result = scanner.scan(frame.image);
    const synthetic::TruthScore s = synthetic::score(result, frame, pattern);
    visible += s.visible, found += s.visible_decoded, decoded += s.decoded, correct += s.correct;
    // Nodes on the outermost pixel columns and rows, where one of their stripes is cut by the
    // frame border (a stripe centred there is found since the ridge search reaches the border).
    for (const GridNode& n : result.nodes) {
      const cv::Point2d& p = n.cam_px;
      if (p.x > 0.5 && p.y > 0.5 && p.x < frame.image.cols - 1.5 && p.y < frame.image.rows - 1.5) continue;
      ++on_border;
      const cv::Point2d prj = synthetic::projector_px_at(frame.truth, p);
      wrong_on_border += std::isfinite(prj.x) && (pattern.col_of_x(prj.x) != n.col || pattern.row_of_y(prj.y) != n.row);
    }
  }
  std::printf("sweep 00-07: visible %d, visible found %d, decoded %d, correct %d; %d on the outermost pixels, %d wrong\n",
              visible, found, decoded, correct, on_border, wrong_on_border);
  ASSERT_GT(visible, 2000);
  // Measured 2272 of 2336 (97.3%; 2270 before the propagation's conflict rule, 2262 before the
  // ridge search reached the frame border, 2251 before the island decoding and the border half
  // pixel, 2241 before the linking, join and set-decoding changes) with GCC 12 Release; clang 14
  // ASan+UBSan renders the same scenes now that the sweep draws its random numbers in a fixed
  // order (they rendered other scenes before).
  // The bar itself (97%; all 20 scenes: 97.5%).
  EXPECT_GE(found, 0.97 * visible);
  EXPECT_GE(correct, 0.995 * decoded);
  EXPECT_GE(on_border, 25);  // measured 33 (12 before the ridge search reached the border)
  EXPECT_EQ(wrong_on_border, 0);
}

// The tracking issue's scene: the textured Lee Perry-Smith head before the textured graf plane,
// dense 1280x800 pattern, room light nearly off. The skin texture dims and tints the stripes and
// the near head widens them to 5-7 px; before the coarse ridge scale and the epipolar set
// decoding the scanner decoded 68 nodes here, none on the head (docs/structured_light.md).
TEST(SyntheticTest, TexturedHeadScene) {
  const LoadedRig rig = sim::default_rig();
  const PatternDescriptor pattern = make_pattern(rig.rig.projector.image_size);
  const Scanner scanner(pattern, rig.rig);
  const synthetic::SweepScene head = synthetic::head_scene(GRIDLIGHT_DATA_DIR);
  const sim::VirtualRig vr(rig.rig, head.scene, head.options);
  const sim::RenderedFrame frame = vr.render(render_pattern(pattern), {}, 2000000);
  const ScanResult result = scanner.scan(frame.image);
  const synthetic::TruthScore s = synthetic::score(result, frame, pattern);
  int on_head = 0;
  for (const GridNode& n : result.nodes) {
    const cv::Point p(static_cast<int>(std::lround(n.cam_px.x)), static_cast<int>(std::lround(n.cam_px.y)));
    if (cv::Rect(0, 0, frame.truth.surface_id.cols, frame.truth.surface_id.rows).contains(p))
      on_head += frame.truth.surface_id.at<int>(p) == 1;
  }
  std::printf("textured head: visible %d, decoded %d (%d on the head), correct %d, visible found %d, median 3D error %.3f mm\n",
              s.visible, s.decoded, on_head, s.correct, s.visible_decoded, s.median_error_mm);
  ASSERT_GT(s.visible, 250);
  // Measured: 252 decoded, 252 correct, 248 of 284 visible found (87.3%), 73 on the head itself;
  // earlier 245 decoded, 245 correct, 243 found (85.6%), 70 on the head
  // (231 decoded, 229 found, 66 on the head before this round's linking and join changes).
  EXPECT_GE(s.decoded, 238);
  EXPECT_GE(on_head, 65);
  EXPECT_GE(s.correct, 0.995 * s.decoded);
  EXPECT_GE(s.visible_decoded, 0.845 * s.visible);  // measured 87.3%
  EXPECT_LE(s.median_error_mm, 0.5);
}

}  // namespace
}  // namespace gridlight
