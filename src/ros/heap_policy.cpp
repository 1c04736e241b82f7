#include "clic/ros/heap_policy.h"

#include <malloc.h>

namespace clic::ros_shell {

void RetainFreedMemory() {
#ifdef M_TRIM_THRESHOLD
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // below this from the heap (a 64-beam cloud is ~3 MB) ...
  mallopt(M_TRIM_THRESHOLD, 64 << 20);  // ... and the heap's free top kept up to this
#endif
}

}  // namespace clic::ros_shell
