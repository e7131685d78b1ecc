#include "sequence_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace gridlight::tracking_testing {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

std::string SequenceReport::summary() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%-10s frames %4d  posed %4d/%-4d (%.1f%%)  rot med %.3f max %.3f deg  pos med %.3f%% max %.3f%%  "
                "false %d  reacq %d  occl-poses %d  noise-poses %d  klt %d  total med %.2f ms",
                to_string(kind), frames, posed, expected, 100.0 * tracked_fraction(), median_rotation_deg,
                max_rotation_deg, median_position_percent, max_position_percent, false_poses, reacquire_frames,
                posed_occluded, noise_poses, klt_frames, median_total_ms);
  return buf;
}

namespace {

void score(SequenceReport& rep, const SyntheticFrame& f, FrameLog log) {
  if (log.result.source == PoseSource::kKlt) ++rep.klt_frames;
  log.occluded = f.occluded;
  log.has_truth = f.truth.has_value();
  if (!f.truth) {
    if (log.result.has_pose()) ++rep.noise_poses;
  } else if (f.occluded) {
    if (log.result.has_pose()) ++rep.posed_occluded;
  } else {
    ++rep.expected;
    if (log.result.has_pose()) {
      ++rep.posed;
      const RigidTransform& est = *log.result.cam_from_world;
      log.rotation_deg = rotation_angle_between(est.R, f.truth->R) * 180.0 / 3.14159265358979323846;
      const cv::Vec3d c_est = est.inverse().t, c_true = f.truth->inverse().t;
      log.position_percent = 100.0 * cv::norm(c_est - c_true) / f.distance;
      if (log.rotation_deg > 5.0 || log.position_percent > 5.0) ++rep.false_poses;
    }
  }
  rep.log.push_back(std::move(log));
}

void finish(SequenceReport& rep, int occlusion_end) {
  std::vector<double> rot, pos, total;
  for (const FrameLog& l : rep.log) {
    total.push_back(l.result.timings.get("total"));
    if (!l.has_truth || l.occluded || !l.result.has_pose()) continue;
    rot.push_back(l.rotation_deg);
    pos.push_back(l.position_percent);
    if (occlusion_end >= 0 && l.index >= occlusion_end && rep.reacquire_frames < 0) {
      rep.reacquire_frames = l.index - occlusion_end;
    }
  }
  rep.median_rotation_deg = median(rot);
  rep.median_position_percent = median(pos);
  rep.max_rotation_deg = rot.empty() ? 0 : *std::max_element(rot.begin(), rot.end());
  rep.max_position_percent = pos.empty() ? 0 : *std::max_element(pos.begin(), pos.end());
  rep.median_total_ms = median(total);
  if (occlusion_end >= 0 && rep.reacquire_frames < 0) rep.reacquire_frames = rep.frames - occlusion_end;  // never
}

}  // namespace

std::vector<SequenceReport> run_sequence(const SyntheticWorld& world, const std::vector<Session*>& sessions,
                                         SequenceKind kind, int frames) {
  const SyntheticWorld::Plan plan = world.plan(kind, frames);
  int occlusion_end = -1;
  for (int i = 1; i < frames; ++i) {
    if (plan.occluded[i - 1] && !plan.occluded[i]) occlusion_end = i;
  }
  std::vector<SequenceReport> reps(sessions.size());
  for (std::size_t k = 0; k < sessions.size(); ++k) {
    reps[k].kind = kind;
    reps[k].frames = frames;
    sessions[k]->reset();
  }
  for (int i = 0; i < frames; ++i) {
    const SyntheticFrame f = world.render(plan, kind, i);
    for (std::size_t k = 0; k < sessions.size(); ++k) {
      FrameLog log;
      log.index = i;
      log.result = sessions[k]->track(f.image);
      score(reps[k], f, std::move(log));
    }
  }
  for (SequenceReport& rep : reps) finish(rep, occlusion_end);
  return reps;
}

SequenceReport run_sequence(const SyntheticWorld& world, Session& session, SequenceKind kind, int frames) {
  return run_sequence(world, std::vector<Session*>{&session}, kind, frames).front();
}

}  // namespace gridlight::tracking_testing
