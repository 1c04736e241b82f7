#include "clic/lidar/feature_extractor.h"
