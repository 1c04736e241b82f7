#pragma once
/// Decoding of compressed images (OpenCV's codecs) for the visual front end.
#include <string>

#include "clic/common/types.h"

namespace clic::visual {

/// Decodes image->compressed (if set) into a grey image in place (data, width, height) and clears
/// it; an image without compressed data is left as it is. False, with the reason, if it cannot be
/// decoded.
bool DecodeImage(Image* image, std::string* error);

}  // namespace clic::visual
