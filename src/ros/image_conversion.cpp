#include "clic/ros/image_conversion.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "clic/ros/time_conversions.h"
#include "clic/visual/image_codec.h"

namespace clic::ros_shell {

bool ConvertImage(const sensor_msgs::Image& msg, Image* out, std::string* error) {
  const std::string& e = msg.encoding;
  int channels = 0, depth = 1;
  int code = -1;
  if (e == "mono8" || e == "8UC1") channels = 1;
  else if (e == "mono16" || e == "16UC1") channels = 1, depth = 2;
  else if (e == "rgb8") channels = 3, code = cv::COLOR_RGB2GRAY;
  else if (e == "bgr8") channels = 3, code = cv::COLOR_BGR2GRAY;
  else if (e == "rgba8") channels = 4, code = cv::COLOR_RGBA2GRAY;
  else if (e == "bgra8") channels = 4, code = cv::COLOR_BGRA2GRAY;
  else {
    *error = "unsupported image encoding '" + e + "' (mono8, mono16, rgb8, bgr8, rgba8, bgra8 are)";
    return false;
  }
  const size_t row = static_cast<size_t>(msg.width) * static_cast<size_t>(channels * depth);
  if (msg.width == 0 || msg.height == 0 || msg.step < row || msg.data.size() < static_cast<size_t>(msg.step) * msg.height) {
    *error = "image data does not match its size (" + std::to_string(msg.width) + "x" + std::to_string(msg.height) +
             ", step " + std::to_string(msg.step) + ", " + std::to_string(msg.data.size()) + " bytes)";
    return false;
  }
  if (depth == 2 && msg.is_bigendian) {
    *error = "big-endian mono16 images are not supported";
    return false;
  }
  out->t_ns = ToNs(msg.header.stamp);
  out->width = static_cast<int>(msg.width);
  out->height = static_cast<int>(msg.height);
  out->data.resize(static_cast<size_t>(msg.width) * msg.height);
  const int type = depth == 2 ? CV_16UC1 : CV_8UC(channels);
  const cv::Mat in(static_cast<int>(msg.height), static_cast<int>(msg.width), type, const_cast<uint8_t*>(msg.data.data()),
                   msg.step);
  cv::Mat grey(out->height, out->width, CV_8UC1, out->data.data());
  if (depth == 2) in.convertTo(grey, CV_8UC1, 1.0 / 256.0);
  else if (code >= 0) cv::cvtColor(in, grey, code);
  else in.copyTo(grey);
  return true;
}

bool ConvertCompressedImage(const sensor_msgs::CompressedImage& msg, Image* out, std::string* error) {
  if (!WrapCompressedImage(msg, out, error)) return false;
  std::string why;
  if (!visual::DecodeImage(out, &why)) {
    *error = "cannot decode the compressed image (format '" + msg.format + "')";
    return false;
  }
  return true;
}

bool WrapCompressedImage(const sensor_msgs::CompressedImage& msg, Image* out, std::string* error) {
  if (msg.data.empty()) {
    *error = "empty compressed image";
    return false;
  }
  out->t_ns = ToNs(msg.header.stamp);
  out->width = out->height = 0;
  out->data.clear();
  out->compressed = msg.data;
  return true;
}

sensor_msgs::Image DrawTrackedImage(const Image& image, const visual::TrackedFrame& frame) {
  sensor_msgs::Image msg;
  msg.header.stamp = FromNs(image.t_ns);
  msg.width = static_cast<uint32_t>(image.width);
  msg.height = static_cast<uint32_t>(image.height);
  msg.encoding = "bgr8";
  msg.step = msg.width * 3;
  msg.data.resize(static_cast<size_t>(msg.step) * msg.height);
  const cv::Mat grey(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.data.data()));
  cv::Mat bgr(image.height, image.width, CV_8UC3, msg.data.data());
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  for (const visual::Feature& f : frame.features) {
    const double a = std::min(1.0, (f.track_length - 1) / 9.0);
    const cv::Scalar color(0, 255 * a, 255 * (1.0 - a));
    cv::circle(bgr, cv::Point(static_cast<int>(std::lround(f.uv.x())), static_cast<int>(std::lround(f.uv.y()))), 3, color,
               2, cv::LINE_AA);
  }
  return msg;
}

}  // namespace clic::ros_shell
