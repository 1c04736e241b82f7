#pragma once
/// Marginalization by the Schur complement (paper Eq. 22-24) and the prior factor it produces.
///
/// The factors touching the states to be dropped are linearized at the current estimate in the
/// tangent space (quaternion blocks through So3Manifold, robust losses by the same
/// reweighting Ceres applies). With H = sum J^T J and b = sum J^T r over those factors, the
/// marginalized quadratic model on the kept states is
///   H* = H_kk - H_km H_mm^-1 H_mk,   b* = b_k - H_km H_mm^-1 b_m          (Eq. 23-24)
/// and the prior residual r(x) = S dx + r0 with dx = x (-) x0 (per block: Log(q0^-1 q) for
/// quaternions, x - x0 otherwise), S^T S = H* and S^T r0 = b*, reproduces it exactly around the
/// linearization point x0 (S from the eigen-decomposition of H*, eigenvalues below a threshold
/// dropped).
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <map>
#include <memory>
#include <set>
#include <vector>

#include "clic/factor/factor_common.h"

namespace clic::factor {

enum class BlockKind { kEuclidean, kQuaternion };

/// One parameter block of the prior: its address, kind and size, and the linearization point.
struct PriorBlock {
  double* address = nullptr;
  BlockKind kind = BlockKind::kEuclidean;
  int size = 0;  ///< ambient size (4 for quaternions)
  std::vector<double> x0;
  int TangentSize() const { return kind == BlockKind::kQuaternion ? 3 : size; }
};

/// r = S (x (-) x0) + r0 over the kept blocks.
class PriorFactor final : public ceres::CostFunction {
 public:
  PriorFactor(std::vector<PriorBlock> blocks, Eigen::MatrixXd sqrt_h, Eigen::VectorXd r0);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  const std::vector<PriorBlock>& Blocks() const { return blocks_; }
  /// Parameter addresses in block order (for Problem::AddResidualBlock).
  std::vector<double*> Addresses() const;
  const Eigen::MatrixXd& SqrtInformation() const { return sqrt_h_; }
  const Eigen::VectorXd& Offset() const { return r0_; }
  /// A random walk of the given variance on a one-dimensional Euclidean block (a slowly drifting
  /// constant): the prior becomes that of x' = x + w, w ~ N(0, variance), the others unchanged.
  /// In information form H' = H - H e (1/variance + e^T H e)^-1 e^T H (Woodbury: the covariance
  /// gains the variance on the block, the mean stays); with u = S e and a = 1 / (1/variance +
  /// |u|^2), S' = K S and r0' = K r0 for K = I - beta u u^T, beta = (1 - sqrt(1 - a |u|^2)) / |u|^2,
  /// so that K^2 = I - a u u^T. False if the block is not one of the prior's 1-D Euclidean blocks.
  bool Diffuse(const double* block, double variance);

 private:
  std::vector<PriorBlock> blocks_;
  Eigen::MatrixXd sqrt_h_;
  Eigen::VectorXd r0_;
};

/// What marginalization integrates out, kept for smoothing: the Gauss-Newton estimate of the
/// marginalized blocks given the kept ones, dx_m = offset + gain dx_k (tangent differences from the
/// linearization point: dx_m = -H_mm^-1 (b_m + H_mk dx_k)). Once later windows move the kept
/// blocks, it moves the marginalized ones along (a fixed-lag smoother's backward pass).
struct Conditional {
  std::vector<PriorBlock> kept, gone;
  Eigen::MatrixXd gain;
  Eigen::VectorXd offset;
  int KeptTangentSize() const;
  /// dx_m of the marginalized blocks (tangent, block after block) for dx_k of the kept ones.
  Eigen::VectorXd Gone(const Eigen::VectorXd& dx_kept) const { return offset + gain * dx_kept; }
};

/// x (-) x0 of a block into dx (tangent size): Log(q0^-1 q) for quaternions, x - x0 otherwise.
void BlockMinus(const PriorBlock& b, const double* x, double* dx);
/// x0 (+) dx of a block into x (ambient size).
void BlockPlus(const PriorBlock& b, const double* dx, double* x);

struct MarginalizationOptions {
  /// Eigenvalues of H* below this are treated as zero (unobservable directions).
  double eigenvalue_threshold = 1e-8;
};

/// Collects factors, then marginalizes a set of their parameter blocks.
class Marginalizer {
 public:
  /// Declares a quaternion block (all others are Euclidean).
  void SetQuaternion(double* block) { quaternions_.insert(block); }
  /// Declares a block that is held constant (e.g. an extrinsic that is not estimated): it is
  /// neither marginalized nor kept in the prior.
  void SetConstant(double* block) { constants_.insert(block); }
  /// A factor of the problem that touches a marginalized block (cost and loss are not owned and
  /// must outlive Marginalize()).
  void AddFactor(const ceres::CostFunction* cost, const ceres::LossFunction* loss, std::vector<double*> blocks);
  /// A factor that enters only the Conditional of Marginalize(), not the prior (information used
  /// again elsewhere, which the prior must not count twice); left out if it does not evaluate.
  void AddConditionalFactor(const ceres::CostFunction* cost, const ceres::LossFunction* loss, std::vector<double*> blocks);
  /// Builds the prior on every other block of the added factors; nullptr if nothing is left or
  /// the linearization fails (a factor does not evaluate).
  /// With `conditional`, also what is needed to move the marginalized blocks later (see Conditional).
  std::unique_ptr<PriorFactor> Marginalize(const std::vector<double*>& marginalized,
                                           const MarginalizationOptions& options = {},
                                           Conditional* conditional = nullptr) const;

 private:
  struct Factor {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    std::vector<double*> blocks;
    bool conditional_only = false;
  };
  BlockKind KindOf(double* block) const {
    return quaternions_.count(block) ? BlockKind::kQuaternion : BlockKind::kEuclidean;
  }
  bool Stack(const Factor& f, const std::map<double*, int>& offset, int row, Eigen::MatrixXd* J_all,
             Eigen::VectorXd* r_all) const;
  std::vector<Factor> factors_;
  std::set<double*> quaternions_;
  std::set<double*> constants_;
};

/// The marginalized quadratic model itself (for tests and diagnostics): H*, b* over `kept`, in
/// the order given, from Gauss-Newton H, b in the tangent space ordered [kept, marginalized].
void SchurComplement(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, int kept_size, Eigen::MatrixXd* H_star,
                     Eigen::VectorXd* b_star);

}  // namespace clic::factor
