#include "clic/common/config.h"
