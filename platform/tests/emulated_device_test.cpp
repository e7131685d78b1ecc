// The emulated device itself: it must answer like the kernel, or the camera tests prove nothing.

#include <fcntl.h>
#include <sys/mman.h>

#include <gtest/gtest.h>

#include <cerrno>

#include "emulated_v4l2_device.hpp"

namespace gridlight::testing {
namespace {

class EmulatedDeviceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fd_ = device_.open("/dev/video7", O_RDWR | O_NONBLOCK);
    ASSERT_GE(fd_, 0);
  }
  // errno of a failing ioctl, 0 on success.
  int call(unsigned long request, void* arg) { return device_.ioctl(fd_, request, arg) == 0 ? 0 : errno; }
  int request_buffers(std::uint32_t count) {
    v4l2_requestbuffers request{};
    request.count = count;
    request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    request.memory = V4L2_MEMORY_MMAP;
    const int error = call(VIDIOC_REQBUFS, &request);
    return error ? -error : int(request.count);
  }
  EmulatedV4l2Device device_;
  int fd_ = -1;
};

TEST_F(EmulatedDeviceTest, OpenOfAnotherPathIsEnoent) {
  EXPECT_EQ(device_.open("/dev/video0", O_RDWR), -1);
  EXPECT_EQ(errno, ENOENT);
}

TEST_F(EmulatedDeviceTest, EnumerationsEndWithEinval) {
  v4l2_fmtdesc desc{};
  desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  desc.index = 0;
  EXPECT_EQ(call(VIDIOC_ENUM_FMT, &desc), 0);
  EXPECT_EQ(desc.pixelformat, V4L2_PIX_FMT_YUYV);
  desc.index = 2;
  EXPECT_EQ(call(VIDIOC_ENUM_FMT, &desc), EINVAL);
  desc.index = 0;
  desc.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  EXPECT_EQ(call(VIDIOC_ENUM_FMT, &desc), EINVAL);

  v4l2_frmsizeenum size{};
  size.pixel_format = V4L2_PIX_FMT_MJPEG;
  size.index = 1;
  EXPECT_EQ(call(VIDIOC_ENUM_FRAMESIZES, &size), 0);
  EXPECT_EQ(size.discrete.width, 1280u);
  size.index = 2;
  EXPECT_EQ(call(VIDIOC_ENUM_FRAMESIZES, &size), EINVAL);
  size.pixel_format = V4L2_PIX_FMT_H264;
  size.index = 0;
  EXPECT_EQ(call(VIDIOC_ENUM_FRAMESIZES, &size), EINVAL);

  v4l2_frmivalenum interval{};
  interval.pixel_format = V4L2_PIX_FMT_YUYV;
  interval.width = 1280;
  interval.height = 720;
  EXPECT_EQ(call(VIDIOC_ENUM_FRAMEINTERVALS, &interval), 0);
  EXPECT_EQ(interval.discrete.denominator, 10u);
  interval.index = 1;
  EXPECT_EQ(call(VIDIOC_ENUM_FRAMEINTERVALS, &interval), EINVAL);
  interval.index = 0;
  interval.width = 1000;  // not a listed size
  EXPECT_EQ(call(VIDIOC_ENUM_FRAMEINTERVALS, &interval), EINVAL);
}

TEST_F(EmulatedDeviceTest, SFmtAdjustsOrRejectsAnUnsupportedFormat) {
  v4l2_format format{};
  format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  format.fmt.pix.pixelformat = V4L2_PIX_FMT_H264;
  format.fmt.pix.width = 700;
  format.fmt.pix.height = 500;
  EXPECT_EQ(call(VIDIOC_S_FMT, &format), 0);
  EXPECT_EQ(format.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
  EXPECT_EQ(format.fmt.pix.width, 640u);
  EXPECT_EQ(format.fmt.pix.bytesperline, 1280u);

  auto config = EmulatedDeviceConfig::webcam();
  config.s_fmt_policy = SFmtPolicy::kRejectUnsupported;
  EmulatedV4l2Device strict(config);
  const int fd = strict.open("/dev/video7", O_RDWR | O_NONBLOCK);
  format.fmt.pix.pixelformat = V4L2_PIX_FMT_H264;
  EXPECT_EQ(strict.ioctl(fd, VIDIOC_S_FMT, &format), -1);
  EXPECT_EQ(errno, EINVAL);
}

TEST_F(EmulatedDeviceTest, BuffersFollowVideobuf2Rules) {
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  EXPECT_EQ(call(VIDIOC_STREAMON, &type), EINVAL);  // no buffers yet
  EXPECT_EQ(request_buffers(1), 2);                 // raised to the minimum
  EXPECT_EQ(request_buffers(100), 8);               // cut to the maximum

  v4l2_format format{};
  format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  EXPECT_EQ(call(VIDIOC_G_FMT, &format), 0);
  EXPECT_EQ(call(VIDIOC_S_FMT, &format), EBUSY);  // buffers allocated

  v4l2_buffer buffer{};
  buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buffer.memory = V4L2_MEMORY_MMAP;
  buffer.index = 8;
  EXPECT_EQ(call(VIDIOC_QUERYBUF, &buffer), EINVAL);
  buffer.index = 1;
  ASSERT_EQ(call(VIDIOC_QUERYBUF, &buffer), 0);
  EXPECT_EQ(device_.mmap(nullptr, buffer.length, PROT_READ, MAP_SHARED, fd_, buffer.m.offset + 1), MAP_FAILED);
  EXPECT_EQ(errno, EINVAL);
  EXPECT_EQ(device_.mmap(nullptr, buffer.length, PROT_READ, MAP_PRIVATE, fd_, buffer.m.offset), MAP_FAILED);
  void* address = device_.mmap(nullptr, buffer.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buffer.m.offset);
  ASSERT_NE(address, MAP_FAILED);

  EXPECT_EQ(call(VIDIOC_QBUF, &buffer), 0);
  EXPECT_EQ(call(VIDIOC_QBUF, &buffer), EINVAL);  // already queued
  v4l2_buffer out{};
  out.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  out.memory = V4L2_MEMORY_MMAP;
  EXPECT_EQ(call(VIDIOC_DQBUF, &out), EINVAL);  // not streaming

  pollfd p{fd_, POLLIN, 0};
  EXPECT_EQ(device_.poll(&p, 1, 100), 1);
  EXPECT_TRUE(p.revents & POLLERR);  // vb2_poll() when not streaming

  EXPECT_EQ(call(VIDIOC_STREAMON, &type), 0);
  EXPECT_EQ(request_buffers(4), -EBUSY);  // streaming
  EXPECT_EQ(device_.poll(&p, 1, 100), 1);
  EXPECT_TRUE(p.revents & POLLIN);
  EXPECT_EQ(call(VIDIOC_DQBUF, &out), 0);
  EXPECT_EQ(out.index, 1u);
  EXPECT_EQ(out.sequence, 0u);
  EXPECT_EQ(out.bytesused, 640u * 480u * 2u);
  EXPECT_EQ(call(VIDIOC_DQBUF, &out), EAGAIN);  // nothing queued, non-blocking
  EXPECT_EQ(device_.poll(&p, 1, 100), 0);       // and poll times out

  EXPECT_EQ(call(VIDIOC_STREAMOFF, &type), 0);
  EXPECT_FALSE(device_.streaming());
  EXPECT_EQ(request_buffers(0), 0);
  EXPECT_EQ(device_.live_mappings(), 1);  // orphaned, still mapped
  EXPECT_EQ(device_.munmap(address, buffer.length), 0);
  EXPECT_EQ(device_.munmap(address, buffer.length), -1);
  EXPECT_EQ(device_.live_mappings(), 0);
}

TEST_F(EmulatedDeviceTest, ControlsClampRejectAndNeedManualMode) {
  v4l2_control control{};
  control.id = V4L2_CID_EXPOSURE_ABSOLUTE;
  control.value = 150;
  EXPECT_EQ(call(VIDIOC_S_CTRL, &control), EACCES);  // auto exposure is on
  control.id = V4L2_CID_EXPOSURE_AUTO;
  control.value = V4L2_EXPOSURE_SHUTTER_PRIORITY;  // not in this menu
  EXPECT_EQ(call(VIDIOC_S_CTRL, &control), EINVAL);
  control.value = V4L2_EXPOSURE_MANUAL;
  EXPECT_EQ(call(VIDIOC_S_CTRL, &control), 0);
  control.id = V4L2_CID_EXPOSURE_ABSOLUTE;
  control.value = 9999;
  EXPECT_EQ(call(VIDIOC_S_CTRL, &control), 0);
  EXPECT_EQ(device_.control_value(V4L2_CID_EXPOSURE_ABSOLUTE), 5000);
  control.id = V4L2_CID_BRIGHTNESS;
  EXPECT_EQ(call(VIDIOC_S_CTRL, &control), EINVAL);
  v4l2_queryctrl query{};
  query.id = V4L2_CID_BRIGHTNESS;
  EXPECT_EQ(call(VIDIOC_QUERYCTRL, &query), EINVAL);
  v4l2_querymenu item{};
  item.id = V4L2_CID_EXPOSURE_AUTO;
  item.index = V4L2_EXPOSURE_SHUTTER_PRIORITY;
  EXPECT_EQ(call(VIDIOC_QUERYMENU, &item), EINVAL);
  item.index = V4L2_EXPOSURE_MANUAL;
  EXPECT_EQ(call(VIDIOC_QUERYMENU, &item), 0);
}

TEST_F(EmulatedDeviceTest, UnplugMakesEveryCallFailLikeTheKernel) {
  device_.unplug();
  v4l2_capability caps{};
  EXPECT_EQ(call(VIDIOC_QUERYCAP, &caps), ENODEV);
  pollfd p{fd_, POLLIN, 0};
  EXPECT_EQ(device_.poll(&p, 1, 100), 1);
  EXPECT_EQ(p.revents & (POLLERR | POLLHUP), POLLERR | POLLHUP);
  EXPECT_EQ(device_.open("/dev/video7", O_RDWR), -1);
  EXPECT_EQ(errno, ENOENT);
  EXPECT_EQ(device_.close(fd_), 0);
  EXPECT_EQ(device_.close(fd_), -1);
  EXPECT_EQ(errno, EBADF);
  device_.replug();
  const int fd = device_.open("/dev/video7", O_RDWR);
  EXPECT_GE(fd, 0);
  EXPECT_EQ(device_.ioctl(fd, VIDIOC_QUERYCAP, &caps), 0);
}

TEST_F(EmulatedDeviceTest, UnknownIoctlIsEnotty) {
  v4l2_input input{};
  EXPECT_EQ(call(VIDIOC_ENUMINPUT, &input), ENOTTY);
  EXPECT_EQ(device_.calls("unknown ioctl"), 1);
}

TEST_F(EmulatedDeviceTest, InjectedFailureHitsOnlyTheNextCall) {
  device_.fail_next("VIDIOC_QUERYCAP", EIO);
  v4l2_capability caps{};
  EXPECT_EQ(call(VIDIOC_QUERYCAP, &caps), EIO);
  EXPECT_EQ(call(VIDIOC_QUERYCAP, &caps), 0);
  EXPECT_EQ(device_.calls("VIDIOC_QUERYCAP"), 2);
}

}  // namespace
}  // namespace gridlight::testing
