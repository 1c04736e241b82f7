#include "clic/ros/pointcloud_conversion.h"
