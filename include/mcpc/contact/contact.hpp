// Contacts as polyhedral wrench cones: eq. (8) and Fig. 2 of the paper.
//
// A contact i has vertices p_ij and at each vertex a friction pyramid with ridges rho_ijk; the
// wrench it can transmit to the robot is w_i = G_i lambda_i, lambda_i >= 0, with the columns
// [rho_ijk; p_ij x rho_ijk] (eq. 8). Two kinds:
// * surface: a convex polygon in the contact frame's xy plane, normal = contact z; it can only
//   push. An optional inner margin shrinks the polygon (the paper's Fig. 3 "inner margins").
// * grasp: one frame per vertex whose z is that pyramid's normal, so pyramids can face each
//   other and the hand can pull (the ladder rungs of Fig. 4 (C)).
//
// Everything is stored in fixed-capacity Eigen storage, so a Contact is a value type that can be
// copied, added to a ContactSet and re-posed without heap allocation. The generators are computed
// once in the contact frame; set_pose() only rotates them (a moving floor costs 2 small products).
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <vector>

#include "mcpc/hal/limb.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc::contact {

class NnlsSolver;

/// Hard storage limits of a Contact (compile time). ContactCapacity configures lower limits.
inline constexpr int kMaxContactVertices = 16;
inline constexpr int kMaxRidgesPerVertex = 8;
inline constexpr int kMaxContactGenerators = kMaxContactVertices * kMaxRidgesPerVertex;

/// Which limb a contact belongs to: the limb index of mcpc::Limb (hal/limb.hpp),
/// to_index(Limb::k...) for the four standard limbs; a plain int so applications can add their own
/// ids (up to kMaxLimbs).
using LimbId = int;
/// The names of the four standard limbs before 0.2 (one limb vocabulary now: mcpc::Limb).
namespace limb {
[[deprecated("use to_index(Limb::kLeftFoot)")]] inline constexpr LimbId kLeftFoot =
    to_index(Limb::kLeftFoot);
[[deprecated("use to_index(Limb::kRightFoot)")]] inline constexpr LimbId kRightFoot =
    to_index(Limb::kRightFoot);
[[deprecated("use to_index(Limb::kLeftHand)")]] inline constexpr LimbId kLeftHand =
    to_index(Limb::kLeftHand);
[[deprecated("use to_index(Limb::kRightHand)")]] inline constexpr LimbId kRightHand =
    to_index(Limb::kRightHand);
}  // namespace limb

/// What a contact is (motion::ContactKind is this enum too).
enum class ContactKind : int {
  kSurface,  ///< unilateral contact on a plane: a convex polygon, friction pyramids at its vertices
  kGrasp,    ///< grasp of a bar: one pyramid frame per point, the pyramids facing each other
};

/// Configured capacity of one contact (<= the hard limits above).
struct ContactCapacity {
  int max_vertices = 8;  ///< Vertices per contact.
  int max_ridges = 8;    ///< Friction pyramid ridges per vertex.
};

/// Surface contact: convex polygon in the contact frame (z = normal pointing into the robot).
struct SurfaceContactParams {
  LimbId limb = to_index(Limb::kLeftFoot);
  std::vector<Vector3d> vertices;  ///< Polygon vertices in the contact frame [m], in order; z = 0.
  double friction = 0.6;           ///< Friction coefficient mu [-] (paper: 0.6 everywhere).
  int ridges = 4;                  ///< Ridges per vertex (friction pyramid edges) [-].
  double inner_margin = 0.0;       ///< Inward offset of every polygon edge [m] (Fig. 3).
  ContactCapacity capacity;

  /// Throws std::invalid_argument ("SurfaceContactParams.<field> = <value>: must be <rule>") for
  /// a field out of range. Whether the margin fits the polygon is checked by Contact::surface().
  void validate() const;
};

/// One vertex of a grasp: its position and the rotation of its pyramid frame (z = normal of the
/// force the environment applies to the robot there), both in the contact frame.
struct GraspVertex {
  Vector3d position = Vector3d::Zero();      ///< [m]
  Matrix3d rotation = Matrix3d::Identity();  ///< pyramid frame in the contact frame
};

/// Grasp contact: one pyramid frame per vertex.
struct GraspContactParams {
  LimbId limb = to_index(Limb::kLeftHand);
  std::vector<GraspVertex> vertices;
  double friction = 0.6;  ///< Friction coefficient mu [-].
  int ridges = 4;         ///< Ridges per vertex [-].
  ContactCapacity capacity;

  /// Throws std::invalid_argument ("GraspContactParams.<field> = <value>: must be <rule>").
  void validate() const;
};

/// A contact and its wrench cone. Construct with surface() or grasp().
class Contact {
 public:
  using Generators = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxContactGenerators>;

  /// Empty placeholder (no generators); used for preallocated slots.
  Contact() = default;

  /// Throws std::invalid_argument (naming the field and value) on fewer than 1 vertex,
  /// non-finite values, mu < 0, ridges < 3, more vertices/ridges than the capacity, a capacity
  /// above the hard limits, a negative margin, or a margin that does not fit the polygon
  /// (a non-convex polygon with a margin is rejected too).
  static Contact surface(const SurfaceContactParams& params);
  static Contact grasp(const GraspContactParams& params);

  /// World pose of the contact frame: rotation (contact -> world) and origin [m]. Returns false
  /// and changes nothing for a non-finite input or a matrix that is no rotation (so3::is_rotation:
  /// orthonormal to 1e-6 and determinant +1; a zero, reflected or scaled matrix gave generators
  /// that made solve_wrench report converged with zero force). Cost: rotating the generators once.
  bool set_pose(const Matrix3d& rotation, const Vector3d& position) noexcept;

  LimbId limb() const noexcept { return limb_; }
  void set_limb(LimbId limb) noexcept { limb_ = limb; }

  /// Distribution weight w_i [-] (not in the paper; default 1 = the paper's problem): the wrench
  /// solvers regularize with eps sum_i w_i ||lambda_i||^2 instead of eps ||lambda||^2, so among
  /// the distributions that produce the same resultant the solution is the w-weighted minimum
  /// norm: a contact with w_i > 1 carries less of what the others can carry (lambda_i ~ 1/w_i),
  /// and a ramp to a large w_i unloads a contact before it is released. Returns false (weight
  /// unchanged) unless 1e-6 <= w <= 1e12.
  bool set_weight(double w) noexcept {
    if (!(w >= 1e-6 && w <= 1e12)) return false;
    weight_ = w;
    return true;
  }
  double weight() const noexcept { return weight_; }
  ContactKind kind() const noexcept { return kind_; }
  double friction() const noexcept { return friction_; }
  int num_vertices() const noexcept { return num_vertices_; }
  int ridges_per_vertex() const noexcept { return ridges_; }
  /// Number of columns of G_i (= vertices x ridges).
  int num_generators() const noexcept { return static_cast<int>(local_.cols()); }
  const Matrix3d& rotation() const noexcept { return rotation_; }
  const Vector3d& position() const noexcept { return position_; }
  /// Vertex j in the contact frame (after the inner margin) [m].
  Vector3d vertex(int j) const noexcept { return vertices_.col(j); }

  /// Generators in the contact frame: columns [rho; p x rho], moment about the contact origin.
  const Generators& local_generators() const noexcept { return local_; }

  /// eq. (8): G_i in world axes with moments about `moment_point` (world) [m], written into
  /// `out` (6 x num_generators). Moments are formed relative to the contact origin, never the
  /// world origin, so the numerics do not depend on where the robot stands.
  /// `out` may be a 6-row block of a larger matrix. simd: the AVX2 + FMA form where the CPU has
  /// it (the same values to rounding; ContactWrenchSolverParams::simd).
  void world_generators(const Vector3d& moment_point, Eigen::Ref<Eigen::MatrixXd> out,
                        bool simd = false) const noexcept;
  /// The same G_i transposed: `out` is num_generators x 6 (each row of G_i contiguous, the
  /// layout of NnlsSolver::solve_transposed), e.g. a block of a larger matrix. simd: the AVX2 +
  /// FMA form where the CPU has it (the same values to rounding; ContactWrenchSolverParams::simd).
  void world_generators_transposed(const Vector3d& moment_point, Eigen::Ref<Eigen::MatrixXd> out,
                                   bool simd = false) const noexcept;

  /// eq. (14) in the contact frame: [force [N]; moment about the contact origin [Nm]]. simd: as
  /// for world_generators().
  Vector6d local_wrench(const Eigen::Ref<const Eigen::VectorXd>& lambda,
                        bool simd = false) const noexcept;
  /// eq. (14) in world axes: [force [N]; moment about the contact origin [Nm]].
  Vector6d world_wrench(const Eigen::Ref<const Eigen::VectorXd>& lambda) const noexcept;
  /// Convert a local wrench to world axes (same reference point, the contact origin).
  Vector6d local_to_world(const Vector6d& local) const noexcept;
  Vector6d world_to_local(const Vector6d& world) const noexcept;

  /// Euclidean distance [N, Nm mixed] from a local wrench to this contact's cone, computed with
  /// the given solver (needs max_rows >= 6, max_cols >= num_generators). noexcept, no allocation.
  /// Returns +inf if the solver is too small or the input is not finite.
  double cone_distance(const Vector6d& local_wrench, NnlsSolver& solver) const noexcept;
  /// True if cone_distance(local_wrench) <= tol. Uses a thread-local solver (allocates on the
  /// first call of each thread); for tests and checks, not the control loop.
  bool contains(const Vector6d& local_wrench, double tol) const;

 private:
  static void append_pyramid(Contact& c, const Vector3d& p, const Matrix3d& frame, double mu,
                             int ridges);

  LimbId limb_ = 0;
  double weight_ = 1.0;
  ContactKind kind_ = ContactKind::kSurface;
  double friction_ = 0.0;
  int num_vertices_ = 0;
  int ridges_ = 0;
  Matrix3d rotation_ = Matrix3d::Identity();
  Vector3d position_ = Vector3d::Zero();
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxContactVertices> vertices_;
  Generators local_;  // contact frame
  // local_ transposed (n x 6, each row of G_i contiguous), for set_pose().
  Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxContactGenerators, 6> local_rows_;
  // Rotated to world axes, moment still about the contact origin; stored transposed (n x 6):
  // the shift of eq. (8) then runs over contiguous rows of G_i.
  Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxContactGenerators, 6> world_;
};

/// Friction pyramid ridges in a frame whose z is the normal: (mu cos t_k, mu sin t_k, 1),
/// t_k = 2 pi k / K. Inner approximation of the Coulomb cone (its ridges lie on the cone).
/// Each ridge has a unit normal component, so its coefficient lambda is the normal force it
/// carries [N] at every mu, and the regularization eps ||lambda||^2 of the wrench solvers means
/// the same at every mu. (With unit ridges lambda was the normal force times sqrt(1 + mu^2):
/// at mu = 1000 the regularization outweighed the fit and two feet standing still let r^d sink
/// 13.5 cm in 2 s, at mu = 1e6 fall freely.)
Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxRidgesPerVertex> friction_pyramid(double mu,
                                                                                     int ridges);

}  // namespace mcpc::contact

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/contact/detail/contact_impl.hpp"
#endif
