#include "clic/factor/marginalization.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace clic::factor {
namespace {

/// Ceres' robust reweighting (Triggs correction, as in ceres::internal::Corrector): scales the
/// residual and the Jacobian so that the Gauss-Newton model of rho(|r|^2) is |r'|^2 + J'.
void ApplyLoss(const ceres::LossFunction* loss, Eigen::VectorXd* r, Eigen::MatrixXd* J) {
  if (!loss) return;
  const double s = r->squaredNorm();
  double rho[3];
  loss->Evaluate(s, rho);
  const double sqrt_rho1 = std::sqrt(std::max(rho[1], 0.0));
  if (s == 0.0 || rho[2] <= 0.0) {
    *r *= sqrt_rho1;
    *J *= sqrt_rho1;
    return;
  }
  const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * s * rho[2] / rho[1]);
  const Eigen::RowVectorXd rt_J = r->transpose() * (*J);
  *J = sqrt_rho1 * (*J - (alpha / s) * (*r) * rt_J);
  *r *= sqrt_rho1 / (1.0 - alpha);
}

/// Tangent Jacobian of a block from Ceres' ambient one.
Eigen::MatrixXd ToTangent(const Eigen::MatrixXd& J_ambient, const double* x, BlockKind kind) {
  if (kind == BlockKind::kEuclidean) return J_ambient;
  return J_ambient * QuatPlusJacobian(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(x)));
}

/// Moore-Penrose inverse of a symmetric PSD matrix (eigenvalues below threshold dropped).
Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& A, double threshold) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (A + A.transpose()));
  const Eigen::VectorXd inv = (es.eigenvalues().array() > threshold).select(es.eigenvalues().array().inverse(), 0.0);
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

// ------------------------------------------------------------------------------------ PriorFactor

PriorFactor::PriorFactor(std::vector<PriorBlock> blocks, Eigen::MatrixXd sqrt_h, Eigen::VectorXd r0)
    : blocks_(std::move(blocks)), sqrt_h_(std::move(sqrt_h)), r0_(std::move(r0)) {
  int tangent = 0;
  for (const PriorBlock& b : blocks_) tangent += b.TangentSize();
  if (sqrt_h_.rows() != r0_.size() || sqrt_h_.cols() != tangent) {
    throw std::invalid_argument("PriorFactor: sqrt_h is " + std::to_string(sqrt_h_.rows()) + "x" +
                                std::to_string(sqrt_h_.cols()) + ", r0 has " + std::to_string(r0_.size()) +
                                " rows and the blocks " + std::to_string(tangent) + " tangent dimensions");
  }
  set_num_residuals(static_cast<int>(r0_.size()));
  for (const PriorBlock& b : blocks_) mutable_parameter_block_sizes()->push_back(b.size);
}

std::vector<double*> PriorFactor::Addresses() const {
  std::vector<double*> out;
  for (const PriorBlock& b : blocks_) out.push_back(b.address);
  return out;
}

bool PriorFactor::Diffuse(const double* block, double variance) {
  int col = 0;
  for (const PriorBlock& b : blocks_) {
    if (b.address == block) {
      if (b.kind != BlockKind::kEuclidean || b.size != 1) return false;
      const Eigen::VectorXd u = sqrt_h_.col(col);
      const double uu = u.squaredNorm();
      if (!(variance > 0.0) || uu == 0.0) return true;  // nothing known about it: nothing to forget
      const double a = 1.0 / (1.0 / variance + uu);
      const double beta = (1.0 - std::sqrt(std::max(0.0, 1.0 - a * uu))) / uu;
      const Eigen::RowVectorXd uS = u.transpose() * sqrt_h_;
      sqrt_h_ -= beta * u * uS;
      r0_ -= beta * u * u.dot(r0_);
      return true;
    }
    col += b.TangentSize();
  }
  return false;
}

bool PriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int rows = static_cast<int>(r0_.size());
  Eigen::VectorXd dx(sqrt_h_.cols());
  int offset = 0;
  for (size_t i = 0; i < blocks_.size(); ++i) {
    BlockMinus(blocks_[i], parameters[i], dx.data() + offset);
    offset += blocks_[i].TangentSize();
  }
  Eigen::Map<Eigen::VectorXd>(residuals, rows) = sqrt_h_ * dx + r0_;
  if (!jacobians) return true;
  offset = 0;
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const PriorBlock& b = blocks_[i];
    const int t = b.TangentSize();
    if (jacobians[i]) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[i], rows, b.size);
      if (b.kind == BlockKind::kQuaternion) {
        // d Log(q0^-1 q Exp(e)) / d e = Jr^-1(dx); ambient = 4 J_tangent P^T.
        const Eigen::Quaterniond q(Eigen::Map<const Eigen::Quaterniond>(parameters[i]));
        const Eigen::MatrixXd J_t = sqrt_h_.middleCols(offset, 3) * so3::RightJacobianInverse(dx.segment<3>(offset).eval());
        J = 4.0 * J_t * QuatPlusJacobian(q).transpose();
      } else {
        J = sqrt_h_.middleCols(offset, t);
      }
    }
    offset += t;
  }
  return true;
}

// ---------------------------------------------------------------------------------- Conditional

int Conditional::KeptTangentSize() const {
  int n = 0;
  for (const PriorBlock& b : kept) n += b.TangentSize();
  return n;
}

void BlockMinus(const PriorBlock& b, const double* x, double* dx) {
  if (b.kind == BlockKind::kQuaternion) {
    Eigen::Map<Eigen::Vector3d> out(dx);
    out = so3::Minus(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(x)),
                     Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(b.x0.data())));
    return;
  }
  for (int k = 0; k < b.size; ++k) dx[k] = x[k] - b.x0[k];
}

void BlockPlus(const PriorBlock& b, const double* dx, double* x) {
  if (b.kind == BlockKind::kQuaternion) {
    const Eigen::Quaterniond q0(Eigen::Map<const Eigen::Quaterniond>(b.x0.data()));
    Eigen::Map<Eigen::Quaterniond> q(x);
    q = so3::Plus(q0, Eigen::Map<const Eigen::Vector3d>(dx));
    return;
  }
  for (int k = 0; k < b.size; ++k) x[k] = b.x0[k] + dx[k];
}

// ----------------------------------------------------------------------------------- Marginalizer

void Marginalizer::AddFactor(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                             std::vector<double*> blocks) {
  factors_.push_back({cost, loss, std::move(blocks)});
}

void Marginalizer::AddConditionalFactor(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                                        std::vector<double*> blocks) {
  factors_.push_back({cost, loss, std::move(blocks), true});
}

void SchurComplement(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, int kept_size, Eigen::MatrixXd* H_star,
                     Eigen::VectorXd* b_star) {
  const int m = static_cast<int>(H.rows()) - kept_size;
  if (m == 0) {  // nothing marginalized: the information as it is
    *H_star = H;
    *b_star = b;
    return;
  }
  const Eigen::MatrixXd Hmm_inv = PseudoInverse(H.bottomRightCorner(m, m), 1e-12);
  const Eigen::MatrixXd Hkm = H.topRightCorner(kept_size, m);
  *H_star = H.topLeftCorner(kept_size, kept_size) - Hkm * Hmm_inv * Hkm.transpose();  // Eq. (23)
  *b_star = b.head(kept_size) - Hkm * Hmm_inv * b.tail(m);
}

/// Writes one factor's whitened residual and tangent Jacobian (loss applied) into rows
/// [row, row + num_residuals) of the stacked system.
bool Marginalizer::Stack(const Factor& f, const std::map<double*, int>& offset, int row, Eigen::MatrixXd* J_all,
                         Eigen::VectorXd* r_all) const {
  const int rows = f.cost->num_residuals();
  const auto& sizes = f.cost->parameter_block_sizes();
  Eigen::VectorXd r(rows);
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J_amb(f.blocks.size());
  std::vector<double*> J_ptr(f.blocks.size(), nullptr);
  for (size_t i = 0; i < f.blocks.size(); ++i) {
    if (constants_.count(f.blocks[i])) continue;  // no Jacobian needed
    J_amb[i].resize(rows, sizes[i]);
    J_ptr[i] = J_amb[i].data();
  }
  if (!f.cost->Evaluate(f.blocks.data(), r.data(), J_ptr.data())) return false;
  // The factor's own columns, block after block, so the loss can reweight them together.
  int cols = 0;
  for (size_t i = 0; i < f.blocks.size(); ++i) {
    if (J_ptr[i]) cols += KindOf(f.blocks[i]) == BlockKind::kQuaternion ? 3 : sizes[i];
  }
  Eigen::MatrixXd J(rows, cols);
  for (size_t i = 0, c = 0; i < f.blocks.size(); ++i) {
    if (!J_ptr[i]) continue;
    const Eigen::MatrixXd Jt = ToTangent(J_amb[i], f.blocks[i], KindOf(f.blocks[i]));
    J.middleCols(c, Jt.cols()) = Jt;
    c += Jt.cols();
  }
  ApplyLoss(f.loss, &r, &J);
  r_all->segment(row, rows) = r;
  for (size_t i = 0, c = 0; i < f.blocks.size(); ++i) {
    if (!J_ptr[i]) continue;
    const int t = KindOf(f.blocks[i]) == BlockKind::kQuaternion ? 3 : sizes[i];
    J_all->block(row, offset.at(f.blocks[i]), rows, t) += J.middleCols(c, t);  // a block may repeat
    c += t;
  }
  return true;
}

std::unique_ptr<PriorFactor> Marginalizer::Marginalize(const std::vector<double*>& marginalized,
                                                       const MarginalizationOptions& options,
                                                       Conditional* conditional) const {
  // Blocks in first-seen order, kept ones first, then the marginalized ones.
  const std::set<double*> drop(marginalized.begin(), marginalized.end());
  std::vector<PriorBlock> kept, gone;
  std::set<double*> seen;
  for (const Factor& f : factors_) {
    for (size_t i = 0; i < f.blocks.size(); ++i) {
      double* x = f.blocks[i];
      if (constants_.count(x) || !seen.insert(x).second) continue;
      const int size = f.cost->parameter_block_sizes()[i];
      (drop.count(x) ? gone : kept).push_back({x, KindOf(x), size, std::vector<double>(x, x + size)});
    }
  }
  if (kept.empty()) return nullptr;
  std::map<double*, int> offset;
  int n = 0, n_kept = 0;
  for (const auto* list : {&kept, &gone}) {
    for (const PriorBlock& b : *list) {
      offset[b.address] = n;
      n += b.TangentSize();
    }
    if (list == &kept) n_kept = n;
  }
  // Stack every factor's rows (the prior's, then the conditional's own), then H = J^T J and
  // g = J^T r in one product per group.
  const auto normal_equations = [&](bool conditional_only, Eigen::MatrixXd* H, Eigen::VectorXd* g) {
    int rows = 0;
    for (const Factor& f : factors_) rows += f.conditional_only == conditional_only ? f.cost->num_residuals() : 0;
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(rows, n);
    Eigen::VectorXd r(rows);
    int row = 0;
    for (const Factor& f : factors_) {
      if (f.conditional_only != conditional_only) continue;
      if (!Stack(f, offset, row, &J, &r)) {
        if (!conditional_only) return false;
        // A conditional-only factor that does not evaluate (a landmark behind the camera) is left out.
        J.middleRows(row, f.cost->num_residuals()).setZero();
        r.segment(row, f.cost->num_residuals()).setZero();
      }
      row += f.cost->num_residuals();
    }
    *H = Eigen::MatrixXd::Zero(n, n);
    H->selfadjointView<Eigen::Lower>().rankUpdate(J.transpose());
    *H = H->selfadjointView<Eigen::Lower>();
    *g = J.transpose() * r;
    return true;
  };
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  if (!normal_equations(false, &H, &g)) return nullptr;
  Eigen::MatrixXd H_star;
  Eigen::VectorXd b_star;
  SchurComplement(H, g, n_kept, &H_star, &b_star);
  if (conditional) {
    const int m = n - n_kept;
    if (std::any_of(factors_.begin(), factors_.end(), [](const Factor& f) { return f.conditional_only; })) {
      Eigen::MatrixXd H_c;
      Eigen::VectorXd g_c;
      normal_equations(true, &H_c, &g_c);
      H += H_c;  // the prior is built already: H, g are needed only for the conditional now
      g += g_c;
    }
    const Eigen::MatrixXd Hmm_inv = PseudoInverse(H.bottomRightCorner(m, m), 1e-12);
    conditional->kept = kept;
    conditional->gone = gone;
    conditional->gain = -Hmm_inv * H.bottomLeftCorner(m, n_kept);
    conditional->offset = -Hmm_inv * g.tail(m);
  }
  // S = sqrt(L) V^T, r0 = sqrt(L)^-1 V^T b*: S^T S = H*, S^T r0 = b*.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (H_star + H_star.transpose()));
  const Eigen::ArrayXd lambda = es.eigenvalues().array();
  const Eigen::ArrayXd keep = (lambda > options.eigenvalue_threshold).cast<double>();
  const Eigen::VectorXd sqrt_l = (lambda.max(0.0).sqrt() * keep).matrix();
  const Eigen::VectorXd inv_sqrt_l = (keep * lambda.max(options.eigenvalue_threshold).sqrt().inverse()).matrix();
  Eigen::MatrixXd S = sqrt_l.asDiagonal() * es.eigenvectors().transpose();
  Eigen::VectorXd r0 = inv_sqrt_l.asDiagonal() * es.eigenvectors().transpose() * b_star;
  return std::make_unique<PriorFactor>(std::move(kept), std::move(S), std::move(r0));
}

}  // namespace clic::factor
