#pragma once
// A loop correction in progress (loop.enable): CloseLoop on copies of the keyscans and the spline,
// on its own thread (loop.async) or already done.
#include <chrono>
#include <future>

#include "clic/estimator/estimator.h"

namespace clic::estimator {

struct Estimator::LoopJob {
  std::future<loop::LoopCorrection> result;
  std::chrono::steady_clock::time_point wall_start;
  int64_t windows_at_start = 0;
};

}  // namespace clic::estimator
