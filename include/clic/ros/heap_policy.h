#pragma once
/// The process's heap policy for the estimator's programs (clic_offline, clic_node).
namespace clic::ros_shell {

/// Keeps freed memory in the heap instead of handing it back to the kernel at once (glibc's
/// trim and mmap thresholds raised to 64 / 32 MB). Every LiDAR message is a few megabytes that is
/// freed a moment later; with the default thresholds each one can come back as fresh pages,
/// zeroed by the kernel on first touch: on an OS1-64 bag of 60 s that was 500,000 page faults and
/// 1.5 s of system time, depending on what else the heap held. Call it first in main.
void RetainFreedMemory();

}  // namespace clic::ros_shell
