#pragma once
/// The time grid of the trajectory and its windows: the first knot at t0, a knot every dt, a
/// window every eta knots (window w covers [T_w, T_w+1), T_w = t0 + w * eta * dt).
#include <cstdint>

namespace clic::estimator {

struct WindowGrid {
  int64_t t0_ns = 0;      ///< the first knot's time (the initialization's)
  int64_t dt_ns = 0;      ///< knot spacing
  int64_t window_ns = 0;  ///< eta * dt
  int64_t WindowStart(int64_t w) const { return t0_ns + w * window_ns; }
  double InvKnotDt() const { return 1e9 / static_cast<double>(dt_ns); }  ///< 1 / knot spacing (1/s)
};

}  // namespace clic::estimator
