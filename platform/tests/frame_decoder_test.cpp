// YUYV and MJPEG decoding, including the JPEG quirks of real webcams.

#include <linux/videodev2.h>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "frame_decoder.hpp"
#include "gridlight/core/error.hpp"

namespace gridlight::v4l2 {
namespace {

cv::Mat test_image(cv::Size size) {
  cv::Mat image(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(std::uint8_t(x * 255 / size.width), std::uint8_t(y * 255 / size.height), 128);
  return image;
}

double mean_diff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Scalar m = cv::mean(d);
  return (m[0] + m[1] + m[2]) / 3;
}

std::vector<std::uint8_t> jpeg_of(const cv::Mat& image) {
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95});
  return jpeg;
}

// Removes the DHT (Huffman table) segments, as many UVC cameras send MJPEG.
std::vector<std::uint8_t> without_huffman_tables(const std::vector<std::uint8_t>& jpeg) {
  std::vector<std::uint8_t> out(jpeg.begin(), jpeg.begin() + 2);
  std::size_t i = 2;
  while (i + 4 <= jpeg.size() && jpeg[i] == 0xFF) {
    const std::uint8_t marker = jpeg[i + 1];
    const std::size_t length = (std::size_t(jpeg[i + 2]) << 8) | jpeg[i + 3];
    if (marker == 0xDA) break;  // start of scan: the rest is entropy-coded data
    if (marker != 0xC4) out.insert(out.end(), jpeg.begin() + long(i), jpeg.begin() + long(i + 2 + length));
    i += 2 + length;
  }
  out.insert(out.end(), jpeg.begin() + long(i), jpeg.end());
  return out;
}

TEST(FrameDecoder, YuyvWhiteBlackAndGrey) {
  // Limited-range luma 235 is white, 16 black; chroma 128 is neutral.
  const std::vector<std::uint8_t> yuyv = {235, 128, 16, 128, 126, 128, 126, 128};
  FrameDecoder decoder(V4L2_PIX_FMT_YUYV, {4, 1}, 0);
  cv::Mat bgr;
  ASSERT_EQ(decoder.decode(yuyv.data(), yuyv.size(), bgr), DecodeResult::kOk);
  EXPECT_NEAR(bgr.at<cv::Vec3b>(0, 0)[1], 255, 1);
  EXPECT_NEAR(bgr.at<cv::Vec3b>(0, 1)[1], 0, 1);
  EXPECT_NEAR(bgr.at<cv::Vec3b>(0, 2)[0], 128, 2);
}

TEST(FrameDecoder, YuyvWithStrideAndShortBuffer) {
  const cv::Size size(8, 2);
  const std::uint32_t stride = 24;
  std::vector<std::uint8_t> yuyv(stride * 2, 0);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 16; x += 2) {
      yuyv[y * stride + x] = 235;
      yuyv[y * stride + x + 1] = 128;
    }
  FrameDecoder decoder(V4L2_PIX_FMT_YUYV, size, stride);
  cv::Mat bgr;
  ASSERT_EQ(decoder.decode(yuyv.data(), stride + 16, bgr), DecodeResult::kOk);  // no padding needed after the last row
  EXPECT_EQ(cv::countNonZero(bgr.reshape(1) < 250), 0);
  std::string why;
  EXPECT_EQ(decoder.decode(yuyv.data(), stride + 15, bgr, &why), DecodeResult::kShort);
  EXPECT_NE(why.find("needs"), std::string::npos);
}

TEST(FrameDecoder, MjpegDecodes) {
  const cv::Mat image = test_image({64, 48});
  const auto jpeg = jpeg_of(image);
  FrameDecoder decoder(V4L2_PIX_FMT_MJPEG, image.size(), 0);
  cv::Mat bgr;
  ASSERT_EQ(decoder.decode(jpeg.data(), jpeg.size(), bgr), DecodeResult::kOk);
  EXPECT_LT(mean_diff(bgr, image), 2.0);
}

TEST(FrameDecoder, MjpegWithoutHuffmanTablesDecodes) {
  const cv::Mat image = test_image({64, 48});
  const auto jpeg = without_huffman_tables(jpeg_of(image));
  ASSERT_LT(jpeg.size(), jpeg_of(image).size());  // the tables really are gone
  FrameDecoder decoder(V4L2_PIX_FMT_MJPEG, image.size(), 0);
  cv::Mat bgr;
  std::string why;
  ASSERT_EQ(decoder.decode(jpeg.data(), jpeg.size(), bgr, &why), DecodeResult::kOk) << why;
  EXPECT_LT(mean_diff(bgr, image), 2.0);
}

TEST(FrameDecoder, BrokenJpegsAreRefused) {
  const cv::Mat image = test_image({64, 48});
  const auto jpeg = jpeg_of(image);
  FrameDecoder decoder(V4L2_PIX_FMT_MJPEG, image.size(), 0);
  cv::Mat bgr;
  EXPECT_EQ(decoder.decode(jpeg.data(), jpeg.size() / 2, bgr), DecodeResult::kCorrupt);  // truncated
  EXPECT_EQ(decoder.decode(jpeg.data(), 3, bgr), DecodeResult::kShort);
  std::vector<std::uint8_t> garbage(500, 0x5A);
  EXPECT_EQ(decoder.decode(garbage.data(), garbage.size(), bgr), DecodeResult::kCorrupt);
  FrameDecoder other_size(V4L2_PIX_FMT_MJPEG, {32, 24}, 0);
  std::string why;
  EXPECT_EQ(other_size.decode(jpeg.data(), jpeg.size(), bgr, &why), DecodeResult::kCorrupt);
  EXPECT_NE(why.find("64x48"), std::string::npos);
  EXPECT_TRUE(bgr.empty());  // nothing was written on failure
}

TEST(FrameDecoder, UnsupportedFormatsAreRefused) {
  EXPECT_THROW(FrameDecoder(V4L2_PIX_FMT_H264, {64, 48}, 0), InvalidArgument);
  EXPECT_THROW(FrameDecoder(V4L2_PIX_FMT_YUYV, {63, 48}, 0), InvalidArgument);
  EXPECT_THROW(FrameDecoder(V4L2_PIX_FMT_YUYV, {64, 48}, 100), InvalidArgument);
}

}  // namespace
}  // namespace gridlight::v4l2
