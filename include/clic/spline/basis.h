#pragma once
/// Uniform B-spline basis of order N (degree N-1), paper Sec. III-A.
///
/// Segment s covers u in [0, 1) and is controlled by knots s .. s+N-1. With the power vector
/// U(u) = [1 u u^2 ... u^(N-1)]^T,
///   Eq. (1): value = sum_m  b_m(u) k_{s+m},                 b = M U       (blending matrix M)
///   Eq. (2): value = k_s + sum_j lambda_j(u) (k_{s+j} - k_{s+j-1}),  lambda = M~ U (cumulative)
/// For N = 4 the cumulative matrix is (1/6) [6 0 0 0; 5 3 -3 1; 1 3 3 -2; 0 0 0 1] (rows j, columns
/// powers; the paper prints its transpose in Eq. (5)). Time derivatives: d/dt = (1/dt) d/du.
#include <Eigen/Core>
#include <type_traits>

namespace clic::spline {

template <int N>
class Basis {
  static_assert(N >= 2, "a B-spline needs order >= 2");

 public:
  using Matrix = Eigen::Matrix<double, N, N>;

  /// M(s, n) = C(N-1, n) / (N-1)! * sum_{l=s}^{N-1} (-1)^(l-s) C(N, l-s) (N-1-l)^(N-1-n).
  static const Matrix& Blending() {
    static const Matrix m = ComputeBlending();
    return m;
  }

  /// M~(j, n) = sum_{s >= j} M(s, n); row 0 is [1 0 ... 0] (lambda_0 = 1).
  static const Matrix& Cumulative() {
    static const Matrix m = ComputeCumulative();
    return m;
  }

  /// d^k/du^k of U(u) = [1 u ... u^(N-1)]^T.
  template <typename T>
  static Eigen::Matrix<T, N, 1> Powers(const T& u, int k) {
    Eigen::Matrix<T, N, 1> p;
    for (int n = 0; n < N; ++n) {
      if (n < k) {
        p(n) = T(0);
        continue;
      }
      double c = 1.0;  // n! / (n-k)!
      for (int i = 0; i < k; ++i) c *= static_cast<double>(n - i);
      T pw = T(1);
      for (int i = 0; i < n - k; ++i) pw *= u;
      p(n) = T(c) * pw;
    }
    return p;
  }

  /// k-th time derivative of the blending weights b(u) (non-cumulative), scaled by inv_dt^k.
  template <typename T>
  static Eigen::Matrix<T, N, 1> Weights(const T& u, int k, double inv_dt) {
    return Times(Blending(), Powers(u, k)) * T(IntPow(inv_dt, k));
  }

  /// k-th time derivative of the cumulative weights lambda(u), scaled by inv_dt^k.
  template <typename T>
  static Eigen::Matrix<T, N, 1> CumulativeWeights(const T& u, int k, double inv_dt) {
    return Times(Cumulative(), Powers(u, k)) * T(IntPow(inv_dt, k));
  }

 private:
  /// m * v for a double matrix and a vector of any scalar (double or ceres::Jet).
  template <typename T>
  static Eigen::Matrix<T, N, 1> Times(const Matrix& m, const Eigen::Matrix<T, N, 1>& v) {
    if constexpr (std::is_same_v<T, double>) {
      return m * v;
    } else {
      return m.template cast<T>() * v;
    }
  }
  static double IntPow(double x, int k) {
    double r = 1.0;
    for (int i = 0; i < k; ++i) r *= x;
    return r;
  }
  static double Binomial(int n, int k) {
    double r = 1.0;
    for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
    return r;
  }
  static Matrix ComputeBlending() {
    double factorial = 1.0;
    for (int i = 2; i < N; ++i) factorial *= i;
    Matrix m;
    for (int s = 0; s < N; ++s) {
      for (int n = 0; n < N; ++n) {
        double sum = 0.0;
        for (int l = s; l < N; ++l) {
          const double sign = ((l - s) % 2 == 0) ? 1.0 : -1.0;
          sum += sign * Binomial(N, l - s) * IntPow(N - 1 - l, N - 1 - n);
        }
        m(s, n) = Binomial(N - 1, n) / factorial * sum;
      }
    }
    return m;
  }
  static Matrix ComputeCumulative() {
    const Matrix& b = Blending();
    Matrix m;
    for (int j = 0; j < N; ++j) m.row(j) = b.bottomRows(N - j).colwise().sum();
    return m;
  }
};

}  // namespace clic::spline
