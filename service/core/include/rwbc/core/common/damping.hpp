#pragma once
/// \file
/// Damping design by double diagonalisation (control law §1): choose D so that every modal
/// coordinate of Λ ẍ + D ẋ + K x = 0 has damping ratio ζ.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace rwbc::core {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// 6-D damping design. Holds its fixed-size eigen-solvers so Compute allocates nothing.
class DampingDesign6 {
 public:
  // The solvers are scratch space: a copy starts with fresh ones. They are initialised on the
  // identity because Eigen leaves their status fields unset until a first compute(), and copying
  // an unset enum is undefined behaviour (UBSan reports it).
  DampingDesign6() noexcept { InitialiseSolvers(); }
  DampingDesign6(const DampingDesign6& /*other*/) noexcept { InitialiseSolvers(); }
  DampingDesign6& operator=(const DampingDesign6& /*other*/) noexcept { return *this; }
  DampingDesign6(DampingDesign6&& /*other*/) noexcept { InitialiseSolvers(); }
  DampingDesign6& operator=(DampingDesign6&& /*other*/) noexcept { return *this; }
  ~DampingDesign6() = default;

  /// D = Λ X diag(2 ζ √λ_i) Xᵀ Λ with K X = Λ X diag(λ), Xᵀ Λ X = I (control law §1).
  /// \param K stiffness, symmetric positive semi-definite (lower triangle read after symmetrising)
  /// \param Lambda inertia, symmetric positive definite
  /// \param zeta damping ratio for every mode
  /// \param D output, 6 × 6 symmetric
  /// \return false if the eigen-solver failed (then D = 2ζ diag(√(K_ii Λ_ii)))
  bool Compute(const Matrix6d& K, const Matrix6d& Lambda, double zeta, Matrix6d& D) noexcept;

  /// The same design from the inverse inertia Λ⁻¹ = J M⁻¹ Jᵀ, which stays finite at kinematic
  /// singularities: Λ = (Λ⁻¹ + ε² I)⁻¹ bounds the inertia by 1/ε² (control law §1, regularised
  /// form). \param eps2 ε² ≥ 0 in 1/kg (1/(kg m²) for the rotational rows).
  bool ComputeFromInverseInertia(const Matrix6d& K, const Matrix6d& Lambda_inv, double eps2,
                                 double zeta, Matrix6d& D) noexcept;

  /// The square-root form D = 2ζ K^{1/2} (K^{1/2} Λ⁻¹ K^{1/2})^{-1/2} K^{1/2} (control law §1),
  /// which needs only Λ⁻¹; requires K ≻ 0 (eigenvalues below `tiny` are treated as zero).
  bool ComputeSquareRootForm(const Matrix6d& K, const Matrix6d& Lambda_inv, double zeta,
                             Matrix6d& D, double tiny = 1e-12) noexcept;

  /// The regularised design of ComputeFromInverseInertia for a diagonal stiffness K = diag(k),
  /// k ≥ 0, in the square-root form: D = 2ζ K^{1/2} S^{+1/2} K^{1/2}, S = K^{1/2} (Λ⁻¹ + ε² I)
  /// K^{1/2}, one 6 × 6 eigen-solve and no inversion (the Cartesian impedances' case, which the
  /// control step takes). Zero stiffnesses are allowed: modes without stiffness get no damping,
  /// as in the generalised form (S^{+1/2} is the pseudo-inverse square root). The result of the
  /// last call is kept, so a second call with the same arguments (the torso's damping, designed
  /// twice per step) costs a comparison. \return false if the eigen-solver failed (then
  /// D = 2ζ diag(√(k_i / (Λ⁻¹_ii + ε²)))).
  bool ComputeDiagonalStiffness(const Eigen::Matrix<double, 6, 1>& k, const Matrix6d& Lambda_inv,
                                double eps2, double zeta, Matrix6d& D) noexcept;

 private:
  void InitialiseSolvers() noexcept {
    const Matrix6d I = Matrix6d::Identity();
    gen_.compute(I, I);
    eig_.compute(I);
    ldlt_.compute(I);
  }
  Eigen::GeneralizedSelfAdjointEigenSolver<Matrix6d> gen_{6};
  Eigen::SelfAdjointEigenSolver<Matrix6d> eig_{6};
  Eigen::LDLT<Matrix6d> ldlt_{6};
  // The arguments and the result of the last ComputeDiagonalStiffness.
  Eigen::Matrix<double, 6, 1> last_k_{Eigen::Matrix<double, 6, 1>::Constant(-1.0)};
  Matrix6d last_Lambda_inv_{Matrix6d::Zero()};
  double last_eps2_{-1.0};
  double last_zeta_{-1.0};
  Matrix6d last_D_{Matrix6d::Zero()};
  bool last_ok_{false};
};

/// Damping of m one-dimensional springs designed jointly (control law §1, §5; the paper's (3)):
/// for m coordinates x = J q (J m × nv, one row per spring) with stiffnesses K = diag(k) and
/// inverse inertia Λ⁻¹ = J M̃⁻¹ Jᵀ (m × m), D = 2ζ K^{1/2} S^{+1/2} K^{1/2} with
/// S = K^{1/2} (Λ⁻¹ + ε² I) K^{1/2} and S^{+1/2} the pseudo-inverse square root of S, as in
/// DampingDesign6::ComputeDiagonalStiffness, so every mode of Λ ẍ + D ẋ + K x = 0 has the
/// damping ratio ζ however strongly the rows are coupled (two parallel rows do not get √2 ζ).
/// Rows with k = 0 get no damping. For m = 1 this is 2ζ √(k / (Λ⁻¹ + ε²)), DampingDesign1.
/// Works on fixed-capacity matrices (at most kMaxRows rows), so Compute allocates nothing.
class DampingDesignN {
 public:
  /// Largest m designed jointly. Sized for the self-collision pairs: the paper's experiment has
  /// 14 pairs active at once, so 32 leaves room while one solve stays a few tens of µs (O(m³)).
  static constexpr int kMaxRows = 32;
  using MatrixMax =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxRows, kMaxRows>;
  using VectorMax = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxRows, 1>;

  // The solver is scratch space: a copy starts with a fresh one (see DampingDesign6).
  DampingDesignN() noexcept { InitialiseSolver(); }
  DampingDesignN(const DampingDesignN& /*other*/) noexcept { InitialiseSolver(); }
  DampingDesignN& operator=(const DampingDesignN& /*other*/) noexcept { return *this; }
  DampingDesignN(DampingDesignN&& /*other*/) noexcept { InitialiseSolver(); }
  DampingDesignN& operator=(DampingDesignN&& /*other*/) noexcept { return *this; }
  ~DampingDesignN() = default;

  /// \param k m stiffnesses (negative ones count as 0), 1 ≤ m ≤ kMaxRows
  /// \param Lambda_inv m × m inverse inertia J M̃⁻¹ Jᵀ, symmetric positive semi-definite
  /// \param eps2 ε² ≥ 0 (units of Λ⁻¹), bounds every mode's inertia by 1/ε²
  /// \param zeta damping ratio for every mode
  /// \param D output, resized to m × m, symmetric
  /// \return false if m is out of range (D = 0) or the eigen-solver failed (then the rows are
  /// damped one by one, D = 2ζ diag(√(k_i / (Λ⁻¹_ii + ε²))))
  bool Compute(const VectorMax& k, const MatrixMax& Lambda_inv, double eps2, double zeta,
               MatrixMax& D) noexcept;

 private:
  void InitialiseSolver() noexcept {
    const MatrixMax I = MatrixMax::Identity(1, 1);
    eig_.compute(I);
  }
  Eigen::SelfAdjointEigenSolver<MatrixMax> eig_{kMaxRows};
  VectorMax k_half_;
  VectorMax s_inv_sqrt_;
  MatrixMax S_;
  MatrixMax W_;
};

/// One-dimensional damping (control law §1): λ = 1 / (j M⁻¹ jᵀ), D = 2 ζ √(λ k).
/// \param k local stiffness V'' (≥ 0)
/// \param j_Minv_jT the scalar j M⁻¹ jᵀ (guarded below by `floor`)
/// \return the damping coefficient D (units of k · s)
[[nodiscard]] double DampingDesign1(double k, double j_Minv_jT, double zeta,
                                    double floor = 1e-9) noexcept;

}  // namespace rwbc::core
