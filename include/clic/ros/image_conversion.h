#pragma once
/// sensor_msgs/Image and sensor_msgs/CompressedImage -> clic::Image (mono8), and the tracked image
/// the node publishes (the image with its features drawn).
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include <string>

#include "clic/common/types.h"
#include "clic/visual/feature_tracker.h"

namespace clic::ros_shell {

/// Accepts mono8, mono16 (scaled by 1/256), rgb8, bgr8, rgba8, bgra8 (converted to grey). Returns
/// false with *error on another encoding or a size that does not match step * height.
bool ConvertImage(const sensor_msgs::Image& msg, Image* out, std::string* error);
/// Decodes JPEG / PNG (format field as image_transport writes it) to grey.
bool ConvertCompressedImage(const sensor_msgs::CompressedImage& msg, Image* out, std::string* error);
/// Keeps it encoded (Image::compressed) for the estimator to decode on its front end's thread.
bool WrapCompressedImage(const sensor_msgs::CompressedImage& msg, Image* out, std::string* error);
/// The image as bgr8 with each feature as a circle, red (new) to green (tracked 10 frames or more).
sensor_msgs::Image DrawTrackedImage(const Image& image, const visual::TrackedFrame& frame);

}  // namespace clic::ros_shell
