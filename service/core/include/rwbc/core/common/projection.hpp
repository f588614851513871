#pragma once
/// \file
/// Null-space projectors of the task hierarchy (control law §3, §4), applied as operators so that
/// no n × n matrix is formed on the cyclic path.

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace rwbc::core {

/// Which projector maps level-2 torques into the null space of the level-1 Jacobian.
enum class ProjectorType {
  kDynamicallyConsistent,  ///< N = I − Jᵀ Λ J M̃⁻¹, Λ = (J M̃⁻¹ Jᵀ)⁻¹ (control law §3)
  kStatic,                 ///< N = I − Jᵀ (J Jᵀ)⁻¹ J
  kNone,                   ///< N = I (level 2 superposed; for experiments)
};

/// Stacked level-1 Jacobian rows (up to 12: both TCPs).
inline constexpr int kMaxTaskRows = 12;
using Matrix12Xd = Eigen::Matrix<double, kMaxTaskRows, Eigen::Dynamic>;
using MatrixX12d = Eigen::Matrix<double, Eigen::Dynamic, kMaxTaskRows>;
using Matrix12d = Eigen::Matrix<double, kMaxTaskRows, kMaxTaskRows>;

/// The level-1 null-space projector N of the stacked Jacobian J (12 × n; unused rows zero).
class TaskSpaceProjector {
 public:
  TaskSpaceProjector() { Lambda_ldlt_.compute(Matrix12d::Identity()); }
  /// Sizes the buffers for n coordinates (configure time).
  explicit TaskSpaceProjector(int n);

  /// Recomputes M̃⁻¹ Jᵀ and Λ = (J M̃⁻¹ Jᵀ + ε² I)⁻¹ (static: M̃ = I). Rows of J that are
  /// identically zero are decoupled (their Λ block is set to the identity).
  /// \param J stacked Jacobian, 12 × n, world-aligned
  /// \param Mt_llt Cholesky of M̃ (ignored for kStatic and kNone)
  /// \param eps2 ε² ≥ 0, regularisation near singularities
  /// \return false if the 12 × 12 factorisation failed (then N = I)
  bool Update(const Eigen::Ref<const Matrix12Xd>& J, const Eigen::LLT<Eigen::MatrixXd>& Mt_llt,
              ProjectorType type, double eps2) noexcept;
  /// As Update, with M̃⁻¹ Jᵀ (n × 12) already computed by the caller (ignored for kStatic).
  bool UpdateWithMinvJT(const Eigen::Ref<const Matrix12Xd>& J,
                        const Eigen::Ref<const MatrixX12d>& Minv_JT, ProjectorType type,
                        double eps2) noexcept;
  /// As UpdateWithMinvJT, with an activation a_r ∈ [0, 1] per row (a task's weight), in the form
  /// of the continuous projector (§4): N = I − Jᵀ A B⁻¹ A J M̃⁻¹, B = A G A + (I − A) diag(G) + ε².
  /// a = 1 gives the projector above; a row at a = 0 decouples exactly, so the null space of a
  /// task switched off is handed to level 2 instead of being left uncontrolled, without a jump.
  bool UpdateWithMinvJT(const Eigen::Ref<const Matrix12Xd>& J,
                        const Eigen::Ref<const MatrixX12d>& Minv_JT, ProjectorType type,
                        double eps2, const Eigen::Matrix<double, kMaxTaskRows, 1>& a) noexcept;
  /// As the weighted UpdateWithMinvJT, with G = J M̃⁻¹ Jᵀ (12 × 12) already computed by the
  /// caller too (the Cartesian tasks need it as well); G is ignored unless the projector is
  /// dynamically consistent.
  bool UpdateWithProducts(const Eigen::Ref<const Matrix12Xd>& J,
                          const Eigen::Ref<const MatrixX12d>& Minv_JT, const Matrix12d& G,
                          ProjectorType type, double eps2,
                          const Eigen::Matrix<double, kMaxTaskRows, 1>& a) noexcept;

  /// tau ← N tau. \warning call Update first.
  void Apply(Eigen::Ref<Eigen::VectorXd> tau) const noexcept;
  /// v ← Nᵀ v. \warning call Update first.
  void ApplyTranspose(Eigen::Ref<Eigen::VectorXd> v) const noexcept;

  /// M̃⁻¹ Jᵀ (n × 12) from the last Update; Jᵀ for the static projector.
  [[nodiscard]] const MatrixX12d& Minv_JT() const noexcept { return Minv_JT_; }
  /// J M̃⁻¹ Jᵀ (12 × 12, unregularised) from the last Update (J Jᵀ for the static projector).
  [[nodiscard]] const Matrix12d& Lambda_inv() const noexcept { return G_; }
  [[nodiscard]] ProjectorType type() const noexcept { return type_; }

 private:
  Matrix12Xd J_;
  MatrixX12d Minv_JT_;
  Matrix12d G_{Matrix12d::Zero()};
  Eigen::LDLT<Matrix12d> Lambda_ldlt_{kMaxTaskRows};
  Eigen::Matrix<double, kMaxTaskRows, 1> a_{Eigen::Matrix<double, kMaxTaskRows, 1>::Ones()};
  // B from G_ and a_ (set by the caller), then its factorisation; a_ of zero rows set to 0.
  bool Factorize(double eps2) noexcept;
  ProjectorType type_{ProjectorType::kNone};
  bool valid_{false};
};

/// Continuous null-space projector for k unilateral rows with activations a_i ∈ [0, 1]
/// (control law §4). [chosen] form, dynamically consistent with M̃ (or static with M̃ = I):
///
///     N_c = I − Jᵀ A B⁻¹ A J M̃⁻¹,   B = A G A + (I − A) diag(G),   G = J M̃⁻¹ Jᵀ.
///
/// N_c = I at A = 0 and the full projector I − Jᵀ G⁻¹ J M̃⁻¹ at A = I; it is continuous in A, and
/// a row with a_i = 0 decouples exactly (its row of A J is zero and B is block-diagonal), so rows
/// may enter and leave the active set without a jump — unlike I − Jᵀ Λ^{1/2} A Λ^{1/2} J M̃⁻¹,
/// whose Λ^{1/2} couples rows even when a_i = 0. For one row it reduces to
/// I − ā jᵀ j M̃⁻¹ / (j M̃⁻¹ jᵀ) with ā = a² / (a² − a + 1), monotone from 0 to 1.
class ContinuousProjector {
 public:
  ContinuousProjector() = default;
  /// Sizes the buffers for n coordinates and at most max_rows rows (configure time).
  ContinuousProjector(int n, int max_rows);

  /// Sets the rows. Rows with a_i ≤ 0 must already be dropped by the caller (or are ignored).
  /// \param Jc k × n rows given as their transposes, n × k
  /// \param Minv_JcT M̃⁻¹ Jcᵀ, n × k (pass Jcᵀ again for the static projector)
  /// \param a activations, k
  /// \return false if B could not be factorised (then N_c = I)
  bool Update(const Eigen::Ref<const Eigen::MatrixXd>& JcT,
              const Eigen::Ref<const Eigen::MatrixXd>& Minv_JcT,
              const Eigen::Ref<const Eigen::VectorXd>& a) noexcept;

  /// Row by row, for rows from several tasks (end stops, manipulability): Clear, AddRow for
  /// each row, then Factorize. Update is the same for rows given as one block.
  void Clear() noexcept { k_ = 0; }
  /// Adds one row j with activation a; a ≤ 0 is dropped (a > 1 counts as 1).
  /// \param jT the row as a column, n
  /// \param Minv_jT M̃⁻¹ jᵀ, n (jᵀ again for the static projector)
  /// \return true if the row was added; false for a ≤ 0 or when max_rows rows are present
  bool AddRow(const Eigen::Ref<const Eigen::VectorXd>& jT,
              const Eigen::Ref<const Eigen::VectorXd>& Minv_jT, double a) noexcept;
  /// Factorises B for the rows added since Clear.
  /// \return false if B is not positive definite (then N_c = I)
  bool Factorize() noexcept;

  /// tau ← N_c tau.
  void Apply(Eigen::Ref<Eigen::VectorXd> tau) noexcept;

  [[nodiscard]] int rows() const noexcept { return k_; }

 private:
  Eigen::MatrixXd JcT_;       // n × max_rows, active rows (already scaled by a) in the first k
  Eigen::MatrixXd Minv_JcT_;  // n × max_rows
  Eigen::MatrixXd L_;         // max_rows², Cholesky factor of B (lower)
  Eigen::VectorXd diagG_;     // max_rows, (1 − a_i) G_ii
  Eigen::VectorXd y_;         // max_rows
  int k_{0};
};

}  // namespace rwbc::core
