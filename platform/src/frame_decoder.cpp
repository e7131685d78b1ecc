#include "frame_decoder.hpp"

#include <linux/videodev2.h>
#include <turbojpeg.h>

#include <opencv2/imgproc.hpp>

#include "gridlight/core/error.hpp"
#include "v4l2_mode.hpp"

namespace gridlight::v4l2 {
namespace {

DecodeResult fail(DecodeResult result, std::string* why, const std::string& text) {
  if (why) *why = text;
  return result;
}

}  // namespace

bool FrameDecoder::supports(std::uint32_t fourcc) { return fourcc == V4L2_PIX_FMT_YUYV || is_mjpeg(fourcc); }

FrameDecoder::FrameDecoder(std::uint32_t fourcc, cv::Size size, std::uint32_t bytes_per_line)
    : fourcc_(fourcc), size_(size), bytes_per_line_(bytes_per_line) {
  if (!supports(fourcc)) throw InvalidArgument("FrameDecoder: unsupported pixel format");
  if (size.width <= 0 || size.height <= 0) throw InvalidArgument("FrameDecoder: empty size");
  if (fourcc == V4L2_PIX_FMT_YUYV) {
    if (size.width % 2) throw InvalidArgument("FrameDecoder: YUYV needs an even width");
    if (bytes_per_line_ == 0) bytes_per_line_ = std::uint32_t(size.width) * 2;
    if (bytes_per_line_ < std::uint32_t(size.width) * 2) throw InvalidArgument("FrameDecoder: YUYV stride below width * 2");
  }
}

FrameDecoder::~FrameDecoder() {
  if (jpeg_) tjDestroy(static_cast<tjhandle>(jpeg_));
}

DecodeResult FrameDecoder::decode(const std::uint8_t* data, std::size_t bytes, cv::Mat& bgr, std::string* why) {
  if (fourcc_ == V4L2_PIX_FMT_YUYV) {
    // The last row needs only its pixels, not the padding after them.
    const std::size_t needed = std::size_t(bytes_per_line_) * (size_.height - 1) + std::size_t(size_.width) * 2;
    if (bytes < needed)
      return fail(DecodeResult::kShort, why, "YUYV frame of " + std::to_string(bytes) + " bytes, needs " + std::to_string(needed));
    const cv::Mat yuyv(size_, CV_8UC2, const_cast<std::uint8_t*>(data), bytes_per_line_);
    cv::Mat out;
    cv::cvtColor(yuyv, out, cv::COLOR_YUV2BGR_YUYV);
    bgr = out;
    return DecodeResult::kOk;
  }
  // A JPEG needs at least its SOI and EOI markers.
  if (bytes < 4) return fail(DecodeResult::kShort, why, "MJPEG frame of " + std::to_string(bytes) + " bytes");
  if (!jpeg_) {
    jpeg_ = tjInitDecompress();
    if (!jpeg_) throw Error(std::string("TurboJPEG: cannot create a decompressor: ") + tjGetErrorStr2(nullptr));
  }
  auto* handle = static_cast<tjhandle>(jpeg_);
  int width = 0, height = 0, subsampling = 0, colorspace = 0;
  if (tjDecompressHeader3(handle, data, static_cast<unsigned long>(bytes), &width, &height, &subsampling, &colorspace) != 0)
    return fail(DecodeResult::kCorrupt, why, std::string("JPEG header: ") + tjGetErrorStr2(handle));
  if (width != size_.width || height != size_.height)
    return fail(DecodeResult::kCorrupt, why,
                "JPEG of " + std::to_string(width) + "x" + std::to_string(height) + " in a " +
                    std::to_string(size_.width) + "x" + std::to_string(size_.height) + " stream");
  cv::Mat out(size_, CV_8UC3);
  // Many UVC cameras leave the Huffman tables out of MJPEG frames; libjpeg-turbo supplies the
  // standard ones, so those decode here without help.
  if (tjDecompress2(handle, data, static_cast<unsigned long>(bytes), out.data, width, int(out.step), height, TJPF_BGR,
                    TJFLAG_STOPONWARNING) != 0)
    return fail(DecodeResult::kCorrupt, why, std::string("JPEG data: ") + tjGetErrorStr2(handle));
  bgr = out;
  return DecodeResult::kOk;
}

}  // namespace gridlight::v4l2
