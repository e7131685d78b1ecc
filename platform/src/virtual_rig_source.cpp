#include "gridlight/platform/virtual_rig_source.hpp"

#include <sstream>

#include "gridlight/core/error.hpp"

namespace gridlight {

VirtualRigSource::VirtualRigSource(std::shared_ptr<const sim::VirtualRig> rig, std::vector<sim::TimedPose> trajectory,
                                   Pacing pacing)
    : rig_(std::move(rig)), trajectory_(std::move(trajectory)), pacer_(pacing) {
  if (!rig_) throw InvalidArgument("VirtualRigSource: rig is null");
  if (trajectory_.empty()) throw InvalidArgument("VirtualRigSource: empty trajectory");
  for (std::size_t i = 1; i < trajectory_.size(); ++i)
    if (!(trajectory_[i].timestamp >= trajectory_[i - 1].timestamp))
      throw InvalidArgument("VirtualRigSource: trajectory time stamps go back at pose " + std::to_string(i));
}

void VirtualRigSource::open() {
  if (open_) throw InvalidState("virtual rig source already open");
  open_ = true;
  next_index_ = 0;
}

void VirtualRigSource::start() {
  if (!open_) throw InvalidState("virtual rig source: start() before open()");
  if (started_) return;
  started_ = true;
  pacer_.restart();
}

FrameStatus VirtualRigSource::next(Frame& frame, std::chrono::milliseconds timeout) {
  if (!started_) throw InvalidState("virtual rig source: next() outside start() and stop()");
  if (next_index_ >= trajectory_.size()) return FrameStatus::kEndOfStream;
  const sim::TimedPose& pose = trajectory_[next_index_];
  if (!pacer_.wait_until_due(pose.timestamp, timeout)) return FrameStatus::kTimeout;
  // The frame index picks the noise, so a run renders the same frames every time.
  sim::RenderedFrame rendered = rig_->render(projector_image_, pose.cam_from_world, next_index_);
  frame.image = rendered.image;
  frame.timestamp = pose.timestamp;
  frame.sequence = next_index_;
  frame.cam_from_world = pose.cam_from_world;
  ++next_index_;
  return FrameStatus::kFrame;
}

void VirtualRigSource::stop() { started_ = false; }

void VirtualRigSource::close() noexcept {
  started_ = false;
  open_ = false;
}

SourceInfo VirtualRigSource::info() const {
  if (!open_) throw InvalidState("virtual rig source not open");
  SourceInfo info;
  info.image_size = rig_->rig().camera.image_size;
  const double span = trajectory_.back().timestamp - trajectory_.front().timestamp;
  info.fps = trajectory_.size() > 1 && span > 0 ? double(trajectory_.size() - 1) / span : 0.0;
  info.frame_count = static_cast<long long>(trajectory_.size());
  std::ostringstream text;
  text << "virtual rig (" << info.image_size.width << "x" << info.image_size.height << ", " << trajectory_.size()
       << " poses)";
  info.description = text.str();
  return info;
}

}  // namespace gridlight
