#include "clic/visual/image_codec.h"

#include <opencv2/imgcodecs.hpp>

namespace clic::visual {

bool DecodeImage(Image* image, std::string* error) {
  if (image->compressed.empty()) return true;
  const cv::Mat buffer(1, static_cast<int>(image->compressed.size()), CV_8UC1, image->compressed.data());
  const cv::Mat grey = cv::imdecode(buffer, cv::IMREAD_GRAYSCALE);
  if (grey.empty() || !grey.isContinuous()) {
    *error = "a compressed image that cannot be decoded";
    return false;
  }
  image->width = grey.cols;
  image->height = grey.rows;
  image->data.assign(grey.datastart, grey.dataend);
  image->compressed.clear();
  image->compressed.shrink_to_fit();
  return true;
}

}  // namespace clic::visual
