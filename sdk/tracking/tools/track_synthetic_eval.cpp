// Full synthetic tracking evaluation (the bars): 300 frames per sequence on the virtual rig,
// 5,000 noise frames, with and without KLT. Prints one table line per sequence and the verdict.
//
//   gridlight_track_synthetic_eval [--frames 300] [--noise 5000] [--klt 0|1|both] [--smoothing 0|1|both]
//                                  [--only orbit,shake]
//                                  [--supersampling 2] [--map scanner|truth] [--ext-gap G --ext-radius R --ext-rms F]
//
// --map scanner (default): the map is anchored on the structured-light Scanner's scan of the
// rendered pattern frame, as in the product. --map truth anchors it on the renderer's depth: a
// diagnostic that separates scan losses from tracking losses, not the bar measurement.
// --smoothing 1 turns on SessionOptions::smoothing (PoseSmoother; --smooth-min-gain G,
// --smooth-velocity-gain B, --smooth-follow S set its options); each line then also gives the
// jitter, the error of the frame-to-frame motion, to compare with the unsmoothed sessions.
//                                  [--dump DIR] [--csv FILE] [--scene SCENE.yml]
//                                  [--max-pos-sigma PERCENT] [--max-rot-sigma DEG]
//                                  [--strict-pos-sigma PERCENT] [--frame-hessian H] [--map-hessian H]
//                                  [--frame-cap N] [--coverage STEP] [--growth 0|1] [--cluster 0|1]
// --growth 1 turns on TrackerOptions::growth (map growth from keyframes) in every session.
// --cluster 0 turns off PoseEstimatorOptions::cluster_seed (seeds from clustered candidates).
// --appearance 0|1 and --alignment 0|1 turn PoseEstimatorOptions::appearance_check and
// appearance_alignment (step 3c') off or on; --app-margin M sets appearance_rival_margin.
// --coverage STEP prints, every STEP frames of each sequence, how many map points the true pose
// puts inside the frame, how many of those a frame keypoint sits on (within 2 px), and how many of
// those keypoints have that map point as their nearest descriptor: where a loss comes from (the
// map out of view, no keypoint detected there, or the descriptor no longer matching).
#include <opencv2/imgcodecs.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <memory>
#include <vector>
#include <set>
#include <string>

#include "gridlight/features/surf.hpp"
#include "gridlight/geometry/camera_model.hpp"
#include "gridlight/tracking/session.hpp"
#include "sequence_evaluation.hpp"
#include "synthetic_sequences.hpp"

using namespace gridlight;
using namespace gridlight::tracking_testing;

int main(int argc, char** argv) {
  int frames = 300, noise = 5000, supersampling = 2;
  const SurfaceMapOptions map_defaults;
  double ext_gap = map_defaults.extension_gap_spacings, ext_radius = map_defaults.extension_radius_spacings;
  double ext_rms = map_defaults.extension_max_rms;
  PoseSmoothingOptions smooth;
  std::string klt = "both", smoothing = "0", dump, csv, only, map = "scanner", scene_file;
  double max_pos_sigma = -1;  // < 0: the default of PoseEstimatorOptions
  double max_rot_sigma = -1, strict_pos_sigma = -1;
  int appearance = -1;
  int alignment = -1;
  double app_margin = -1;
  double frame_hessian = -1, map_hessian = -1;  // < 0: SessionOptions' defaults
  int frame_cap = -1;
  int coverage_step = 0;
  int growth = -1;  // < 0: the default of MapGrowthOptions
  int cluster = -1;  // < 0: the default of PoseEstimatorOptions::cluster_seed
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--frames") frames = std::atoi(v.c_str());
    else if (a == "--noise") noise = std::atoi(v.c_str());
    else if (a == "--klt") klt = v;
    else if (a == "--smoothing") smoothing = v;
    else if (a == "--smooth-min-gain") smooth.min_gain = std::atof(v.c_str());
    else if (a == "--smooth-velocity-gain") smooth.velocity_gain = std::atof(v.c_str());
    else if (a == "--smooth-follow") smooth.follow_sigmas = std::atof(v.c_str());
    else if (a == "--dump") dump = v;
    else if (a == "--csv") csv = v;
    else if (a == "--only") only = v;
    else if (a == "--supersampling") supersampling = std::atoi(v.c_str());
    else if (a == "--map") map = v;
    else if (a == "--scene") scene_file = v;
    else if (a == "--max-pos-sigma") max_pos_sigma = std::atof(v.c_str());
    else if (a == "--max-rot-sigma") max_rot_sigma = std::atof(v.c_str());
    else if (a == "--strict-pos-sigma") strict_pos_sigma = std::atof(v.c_str());
    else if (a == "--appearance") appearance = std::atoi(v.c_str());
    else if (a == "--alignment") alignment = std::atoi(v.c_str());
    else if (a == "--app-margin") app_margin = std::atof(v.c_str());
    else if (a == "--ext-gap") ext_gap = std::atof(v.c_str());
    else if (a == "--ext-radius") ext_radius = std::atof(v.c_str());
    else if (a == "--ext-rms") ext_rms = std::atof(v.c_str());
    else if (a == "--frame-hessian") frame_hessian = std::atof(v.c_str());
    else if (a == "--map-hessian") map_hessian = std::atof(v.c_str());
    else if (a == "--frame-cap") frame_cap = std::atoi(v.c_str());
    else if (a == "--coverage") coverage_step = std::atoi(v.c_str());
    else if (a == "--growth") growth = std::atoi(v.c_str());
    else if (a == "--cluster") cluster = std::atoi(v.c_str());
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (map != "scanner" && map != "truth") {
    std::fprintf(stderr, "--map must be scanner or truth, not %s\n", map.c_str());
    return 2;
  }
  const MapSource source = map == "scanner" ? MapSource::kScanner : MapSource::kGroundTruthDepth;
  std::unique_ptr<SyntheticWorld> made;
  try {
    made = std::make_unique<SyntheticWorld>(GRIDLIGHT_DATA_DIR, supersampling, scene_file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cannot make the synthetic world: %s\n", e.what());
    return 2;
  }
  const SyntheticWorld& world = *made;
  const sim::RenderedFrame ref = world.reference();
  if (!dump.empty()) cv::imwrite(dump + "/reference.png", ref.image);
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "klt,smooth,sequence,frame,occluded,state,reason,source,inliers,rms_px,rot_err_deg,pos_err_pct,total_ms,app_visible,app_fraction,rival_app_fraction,twin_app_fraction\n";
  }
  bool all_pass = true;
  std::vector<int> modes, smooth_modes;
  for (int k = 0; k < 2; ++k) {
    for (int sm = 0; sm < 2; ++sm) {
      if ((klt == "both" || klt == std::to_string(k)) && (smoothing == "both" || smoothing == std::to_string(sm))) {
        modes.push_back(k);
        smooth_modes.push_back(sm);
      }
    }
  }
  std::vector<std::unique_ptr<Session>> sessions;
  std::vector<Session*> raw;
  ScanResult scan;
  for (std::size_t m = 0; m < modes.size(); ++m) {
    SessionOptions options;
    options.tracker.klt.enabled = modes[m] != 0;
    options.smoothing = smooth;
    options.smoothing.enabled = smooth_modes[m] != 0;
    options.map.extension_gap_spacings = ext_gap;
    options.map.extension_radius_spacings = ext_radius;
    options.map.extension_max_rms = ext_rms;
    if (max_pos_sigma >= 0) options.tracker.pose.max_position_sigma_percent = max_pos_sigma;
    if (max_rot_sigma >= 0) options.tracker.pose.max_rotation_sigma_deg = max_rot_sigma;
    if (strict_pos_sigma >= 0) options.tracker.pose.strict_max_position_sigma_percent = strict_pos_sigma;
    if (appearance >= 0) options.tracker.pose.appearance_check = appearance != 0;
    if (alignment >= 0) options.tracker.pose.appearance_alignment = alignment != 0;
    if (app_margin > 0) options.tracker.pose.appearance_rival_margin = app_margin;
    if (frame_hessian >= 0) options.frame_features.hessian_threshold = frame_hessian;
    if (map_hessian >= 0) options.map_features.hessian_threshold = map_hessian;
    if (frame_cap >= 0) options.frame_features.max_keypoints = frame_cap;
    if (growth >= 0) options.tracker.growth.enabled = growth != 0;
    if (cluster >= 0) options.tracker.pose.cluster_seed = cluster != 0;
    sessions.push_back(make_scanned_session(world, options, source, &scan));
    raw.push_back(sessions.back().get());
  }
  if (!dump.empty()) cv::imwrite(dump + "/pattern_frame.png", world.pattern_frame());
  const Session& first = *sessions.front();
  int scanned_px = 0;
  if (!scan.depth.empty()) scanned_px = cv::countNonZero(scan.depth > 0);
  std::printf("map source: %s; scan: %zu nodes, %d depth pixels\n", to_string(source), scan.nodes.size(), scanned_px);
  std::printf("map: %zu points (%d detected, %d off surface, %d on depth edges, %d of the kept on the plane extension)\n",
              first.map().size(), first.map_stats().detected, first.map_stats().off_surface,
              first.map_stats().discontinuity, first.map_stats().extended);
  // Map-point depth error against the renderer's depth, for points on the scan's mesh and for the
  // plane-extension ones apart (an extended point is one the mesh depth does not cover).
  {
    std::vector<double> mesh_err, ext_err;
    for (std::size_t i = 0; i < first.map().size(); ++i) {
      double zt = 0, zs = 0;
      if (!interpolate_depth(ref.truth.depth, first.map().keypoints[i].pt, &zt)) continue;
      const double err = 100.0 * std::abs(first.map().points[i].z - zt) / zt;
      (interpolate_depth(scan.depth, first.map().keypoints[i].pt, &zs) ? mesh_err : ext_err).push_back(err);
    }
    for (auto* v : {&mesh_err, &ext_err}) std::sort(v->begin(), v->end());
    auto q = [](const std::vector<double>& v, double f) { return v.empty() ? 0.0 : v[static_cast<std::size_t>(f * (v.size() - 1))]; };
    std::printf("map depth error vs truth (%% of depth): mesh %zu points median %.3f p95 %.3f max %.3f; "
                "extension %zu points median %.3f p95 %.3f max %.3f\n",
                mesh_err.size(), q(mesh_err, 0.5), q(mesh_err, 0.95), q(mesh_err, 1.0), ext_err.size(), q(ext_err, 0.5),
                q(ext_err, 0.95), q(ext_err, 1.0));
  }
  for (SequenceKind kind : {SequenceKind::kOrbit, SequenceKind::kPushPull, SequenceKind::kShake,
                            SequenceKind::kOcclusion, SequenceKind::kNoise}) {
    if (!only.empty() && only.find(to_string(kind)) == std::string::npos) continue;
    const int n = kind == SequenceKind::kNoise ? noise : frames;
    if (n < 2) continue;
    const std::vector<SequenceReport> reps = run_sequence(world, raw, kind, n);
    const SyntheticWorld::Plan plan = world.plan(kind, n);
    if (coverage_step > 0 && kind != SequenceKind::kNoise) {
      cv::Ptr<Surf> detector = Surf::create(raw.front()->options().frame_features);
      const SurfaceMap& m = first.map();
      for (int i = 0; i < n; i += coverage_step) {
        if (!plan.poses[i]) continue;
        const SyntheticFrame f = world.render(plan, kind, i);
        std::vector<cv::KeyPoint> kps;
        cv::Mat desc, grey;
        cv::cvtColor(f.image, grey, cv::COLOR_BGR2GRAY);
        detector->detectAndCompute(grey, cv::noArray(), kps, desc);
        std::vector<cv::DMatch> nearest_of;  // each frame keypoint's nearest map descriptor
        if (!kps.empty()) cv::BFMatcher(cv::NORM_L2).match(desc, m.descriptors, nearest_of);
        int in_view = 0, detected = 0, nearest = 0;
        for (std::size_t p = 0; p < m.points.size(); ++p) {
          const cv::Point3d pc = plan.poses[i]->apply(cv::Point3d(m.points[p]));
          if (pc.z <= 0) continue;
          const cv::Point2d px = project(world.rig().camera, pc);
          if (px.x < 0 || px.y < 0 || px.x >= grey.cols || px.y >= grey.rows) continue;
          ++in_view;
          int best = -1;
          double best_d = 2.0;
          for (std::size_t q = 0; q < kps.size(); ++q) {
            const double d = cv::norm(cv::Point2d(kps[q].pt) - px);
            if (d < best_d) best_d = d, best = static_cast<int>(q);
          }
          if (best < 0) continue;
          ++detected;
          nearest += nearest_of[best].trainIdx == static_cast<int>(p);
        }
        if (!dump.empty()) {
          cv::Mat vis = f.image.clone();
          for (const cv::KeyPoint& kp : kps) cv::circle(vis, kp.pt, 2, cv::Scalar(255, 0, 0), 1);
          for (const cv::Point3f& q : m.points) {
            const cv::Point3d pc = plan.poses[i]->apply(cv::Point3d(q));
            if (pc.z > 0) cv::drawMarker(vis, project(world.rig().camera, pc), cv::Scalar(0, 255, 0), cv::MARKER_CROSS, 5);
          }
          cv::imwrite(dump + "/coverage_" + to_string(kind) + "_" + std::to_string(i) + ".png", vis);
        }
        std::printf("   coverage %s frame %3d: %zu keypoints; map points in view %d, keypoint on them %d, nearest descriptor %d\n",
                    to_string(kind), i, kps.size(), in_view, detected, nearest);
      }
    }
    for (std::size_t k = 0; k < reps.size(); ++k) {
      const SequenceReport& rep = reps[k];
      std::printf("klt %d smooth %d  %s\n", modes[k], smooth_modes[k], rep.summary().c_str());
      // Jitter: the error of the frame-to-frame motion between consecutive posed frames (what an
      // overlay shows as shaking), rotation in degrees and camera-centre step in % of the distance.
      std::vector<double> jitter_rot, jitter_pos;
      for (std::size_t i = 1; i < rep.log.size(); ++i) {
        const FrameLog &a = rep.log[i - 1], &b = rep.log[i];
        if (!a.result.has_pose() || !b.result.has_pose() || !plan.poses[a.index] || !plan.poses[b.index]) continue;
        const RigidTransform est = *b.result.cam_from_world * a.result.cam_from_world->inverse();
        const RigidTransform truth = *plan.poses[b.index] * plan.poses[a.index]->inverse();
        jitter_rot.push_back(rotation_angle_between(est.R, truth.R) * 180.0 / 3.14159265358979323846);
        const cv::Vec3d step_est = b.result.cam_from_world->target_origin_in_source() -
                                   a.result.cam_from_world->target_origin_in_source();
        const cv::Vec3d step_true =
            plan.poses[b.index]->target_origin_in_source() - plan.poses[a.index]->target_origin_in_source();
        const double distance = cv::norm(plan.poses[b.index]->target_origin_in_source() - world.target());
        jitter_pos.push_back(100.0 * cv::norm(step_est - step_true) / distance);
      }
      if (!jitter_rot.empty()) {
        auto median = [](std::vector<double> v) {
          std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
          return v[v.size() / 2];
        };
        std::printf("   jitter (%zu consecutive pairs): rot med %.4f deg  pos med %.4f%%\n", jitter_rot.size(),
                    median(jitter_rot), median(jitter_pos));
      }
      bool pass = rep.false_poses == 0 && rep.noise_poses == 0 && rep.posed_occluded == 0;
      if (kind != SequenceKind::kNoise) {
        pass = pass && rep.median_rotation_deg <= 0.3 && rep.median_position_percent <= 0.5 &&
               rep.tracked_fraction() >= 0.98;
      }
      if (kind == SequenceKind::kOcclusion) pass = pass && rep.reacquire_frames >= 0 && rep.reacquire_frames <= 3;
      all_pass = all_pass && pass;
      if (!pass) std::printf("   ^ FAILS a bar\n");
      if (out) {
        for (const FrameLog& l : rep.log) {
          out << modes[k] << ',' << smooth_modes[k] << ',' << to_string(kind) << ',' << l.index << ',' << l.occluded << ','
              << to_string(l.result.state) << ",\"" << to_string(l.result.reason) << "\"," << to_string(l.result.source)
              << ',' << l.result.inliers << ',' << l.result.rms_px << ',' << l.rotation_deg << ','
              << l.position_percent << ',' << l.result.timings.get("total") << ',' << l.result.appearance.visible << ','
              << l.result.appearance.fraction() << ',' << l.result.rival_appearance.fraction() << ','
              << l.result.twin_appearance.fraction() << '\n';
        }
      }
    }
    std::fflush(stdout);
    if (!dump.empty() && kind != SequenceKind::kNoise) {
      const auto plan = world.plan(kind, n);
      for (int i : {0, n / 4, n / 2, 3 * n / 4}) {
        cv::imwrite(dump + "/" + to_string(kind) + "_" + std::to_string(i) + ".png", world.render(plan, kind, i).image);
      }
    }
  }
  std::printf("%s\n", all_pass ? "ALL BARS MET" : "SOME BARS NOT MET");
  return all_pass ? 0 : 1;
}
