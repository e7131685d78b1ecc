#pragma once
// The virtual rig as a frame source: renders a camera trajectory, one frame per pose, with the
// projector showing whatever set_projector_image() was given last. Frames carry the pose they were
// rendered at (Frame::cam_from_world) as ground truth, and the pose's time stamp.

#include <memory>
#include <vector>

#include "gridlight/platform/frame_pacer.hpp"
#include "gridlight/platform/frame_source.hpp"
#include "gridlight/sim/virtual_rig.hpp"

namespace gridlight {

class VirtualRigSource final : public FrameSource {
 public:
  // Throws InvalidArgument for a null rig, an empty trajectory, or time stamps that go back.
  VirtualRigSource(std::shared_ptr<const sim::VirtualRig> rig, std::vector<sim::TimedPose> trajectory,
                   Pacing pacing = Pacing::kAsFastAsPossible);

  void open() override;
  void start() override;
  FrameStatus next(Frame& frame, std::chrono::milliseconds timeout) override;
  void stop() override;
  void close() noexcept override;
  bool is_open() const override { return open_; }
  bool is_started() const override { return started_; }
  SourceInfo info() const override;

  // What the projector shows from the next frame on (BGR8 or BGR float, any size; empty: off).
  // This is how an application "projects" its pattern when the rig is virtual.
  void set_projector_image(cv::Mat image) { projector_image_ = std::move(image); }
  const sim::VirtualRig& rig() const { return *rig_; }
  const std::vector<sim::TimedPose>& trajectory() const { return trajectory_; }

 private:
  std::shared_ptr<const sim::VirtualRig> rig_;
  std::vector<sim::TimedPose> trajectory_;
  cv::Mat projector_image_;
  std::size_t next_index_ = 0;
  bool open_ = false, started_ = false;
  FramePacer pacer_;
};

}  // namespace gridlight
