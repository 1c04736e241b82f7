// sensor_msgs images -> clic::Image, and the tracked image the node publishes.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "clic/ros/image_conversion.h"

namespace clic::ros_shell {
namespace {

sensor_msgs::Image Make(const std::string& encoding, int w, int h, int channels, int bytes_per_channel) {
  sensor_msgs::Image m;
  m.header.stamp.fromNSec(1600000000123456789ULL);
  m.encoding = encoding;
  m.width = static_cast<uint32_t>(w);
  m.height = static_cast<uint32_t>(h);
  m.step = static_cast<uint32_t>(w * channels * bytes_per_channel);
  m.data.assign(static_cast<size_t>(m.step) * h, 0);
  return m;
}

TEST(ImageConversion, Mono8KeepsPixelsAndStamp) {
  sensor_msgs::Image m = Make("mono8", 4, 3, 1, 1);
  for (size_t i = 0; i < m.data.size(); ++i) m.data[i] = static_cast<uint8_t>(10 * i);
  Image out;
  std::string error;
  ASSERT_TRUE(ConvertImage(m, &out, &error)) << error;
  EXPECT_EQ(out.t_ns, 1600000000123456789LL);
  EXPECT_EQ(out.width, 4);
  EXPECT_EQ(out.height, 3);
  ASSERT_EQ(out.data.size(), 12u);
  for (size_t i = 0; i < 12; ++i) EXPECT_EQ(out.data[i], 10 * i);
}

TEST(ImageConversion, ColourIsConvertedToGrey) {
  sensor_msgs::Image rgb = Make("rgb8", 2, 1, 3, 1);
  rgb.data = {255, 0, 0, 0, 0, 255};  // red, blue
  sensor_msgs::Image bgr = rgb;
  bgr.encoding = "bgr8";
  Image a, b;
  std::string error;
  ASSERT_TRUE(ConvertImage(rgb, &a, &error)) << error;
  ASSERT_TRUE(ConvertImage(bgr, &b, &error)) << error;
  // Luma 0.299 R + 0.114 B: red is brighter than blue in rgb8, and swapped when read as bgr8.
  EXPECT_NEAR(a.data[0], 76, 1);
  EXPECT_NEAR(a.data[1], 29, 1);
  EXPECT_EQ(b.data[0], a.data[1]);
  EXPECT_EQ(b.data[1], a.data[0]);
}

TEST(ImageConversion, Mono16IsScaled) {
  sensor_msgs::Image m = Make("mono16", 1, 1, 1, 2);
  const uint16_t v = 0x8000;
  m.is_bigendian = 0;
  m.data = {static_cast<uint8_t>(v & 0xff), static_cast<uint8_t>(v >> 8)};
  Image out;
  std::string error;
  ASSERT_TRUE(ConvertImage(m, &out, &error)) << error;
  EXPECT_EQ(out.data[0], 128);
}

TEST(ImageConversion, BadMessagesAreRefusedWithAReason) {
  Image out;
  std::string error;
  sensor_msgs::Image m = Make("32FC1", 2, 2, 1, 4);
  EXPECT_FALSE(ConvertImage(m, &out, &error));
  EXPECT_NE(error.find("32FC1"), std::string::npos) << error;
  m = Make("mono8", 4, 4, 1, 1);
  m.data.resize(10);  // truncated
  error.clear();
  EXPECT_FALSE(ConvertImage(m, &out, &error));
  EXPECT_FALSE(error.empty());
  sensor_msgs::CompressedImage c;
  c.format = "jpeg";
  c.data = {1, 2, 3};
  error.clear();
  EXPECT_FALSE(ConvertCompressedImage(c, &out, &error));
  EXPECT_FALSE(error.empty());
}

TEST(ImageConversion, CompressedJpegDecodesToGrey) {
  cv::Mat grey(24, 32, CV_8UC1);
  for (int r = 0; r < grey.rows; ++r)
    for (int c = 0; c < grey.cols; ++c) grey.at<uint8_t>(r, c) = static_cast<uint8_t>(8 * c);
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", grey, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95}));
  sensor_msgs::CompressedImage c;
  c.header.stamp.fromNSec(42);
  c.format = "mono8; jpeg compressed ";
  c.data = jpeg;
  Image out;
  std::string error;
  ASSERT_TRUE(ConvertCompressedImage(c, &out, &error)) << error;
  EXPECT_EQ(out.t_ns, 42);
  ASSERT_EQ(out.width, 32);
  ASSERT_EQ(out.height, 24);
  double max_error = 0;
  for (int r = 0; r < 24; ++r)
    for (int col = 0; col < 32; ++col)
      max_error = std::max(max_error, std::abs(double(out.data[r * 32 + col]) - 8.0 * col));
  EXPECT_LT(max_error, 12.0);
}

TEST(ImageConversion, TrackedImageDrawsFeatures) {
  Image img{7, 40, 30, std::vector<uint8_t>(40 * 30, 100), {}};
  visual::TrackedFrame frame;
  frame.t_ns = 7;
  frame.features.push_back({1, Eigen::Vector2d(10, 10), 1});   // new: red
  frame.features.push_back({2, Eigen::Vector2d(30, 20), 20});  // long track: green
  const sensor_msgs::Image m = DrawTrackedImage(img, frame);
  EXPECT_EQ(m.encoding, "bgr8");
  ASSERT_EQ(m.width, 40u);
  ASSERT_EQ(m.height, 30u);
  EXPECT_EQ(m.header.stamp.toNSec(), 7u);
  auto pixel = [&](int u, int v) { return &m.data[static_cast<size_t>(v) * m.step + 3 * u]; };
  // Untouched background stays grey; near each feature there is colour.
  EXPECT_EQ(pixel(0, 29)[0], 100);
  EXPECT_EQ(pixel(0, 29)[2], 100);
  bool red = false, green = false;
  for (int v = 5; v <= 15; ++v)
    for (int u = 5; u <= 15; ++u) red = red || (pixel(u, v)[2] > 200 && pixel(u, v)[1] < 80);
  for (int v = 15; v <= 25; ++v)
    for (int u = 25; u <= 35; ++u) green = green || (pixel(u, v)[1] > 200 && pixel(u, v)[2] < 80);
  EXPECT_TRUE(red);
  EXPECT_TRUE(green);
}

}  // namespace
}  // namespace clic::ros_shell
