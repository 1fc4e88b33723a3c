#pragma once
#include "mcpc/contact/contact.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"
#include "mcpc/contact/detail/contact_kernels.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc::contact {

namespace detail {

constexpr double kPi = 3.14159265358979323846;

MCPC_INLINE std::string vec(const Vector3d& v) {
  return "(" + param::format_value(v.x()) + ", " + param::format_value(v.y()) + ", " +
         param::format_value(v.z()) + ")";
}

MCPC_COLD MCPC_INLINE void check_common(const char* type, const ContactCapacity& cap,
                                        std::size_t vertices, double friction, int ridges) {
  param::int_in(type, "capacity.max_vertices", cap.max_vertices, 1, kMaxContactVertices);
  param::int_in(type, "capacity.max_ridges", cap.max_ridges, 3, kMaxRidgesPerVertex);
  param::int_in(type, "vertices.size()", static_cast<long long>(vertices), 1, cap.max_vertices);
  param::non_negative(type, "friction", friction);
  param::int_in(type, "ridges", ridges, 3, cap.max_ridges);
}

MCPC_INLINE double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Shrinks a polygon (xy of the vertices, in order) by moving every edge inward by `margin`.
MCPC_COLD MCPC_INLINE void shrink_polygon(std::vector<Vector3d>& v, double margin) {
  const char* type = "SurfaceContactParams";
  const std::size_t n = v.size();
  if (n == 1) param::fail(type, "inner_margin", margin, "0 for a point contact", "m");
  double extent = 0.0;
  for (const auto& p : v)
    extent = std::max(extent, (p - v[0]).norm());
  double area2 = 0.0;  // twice the signed area
  for (std::size_t i = 0; i < n; ++i) {
    area2 += cross2(v[i].head<2>(), v[(i + 1) % n].head<2>());
  }
  if (n == 2 || std::abs(area2) <= 1e-12 * extent * extent) {
    // Degenerate (segment): shrink the extent along the line affinely by `margin` at both ends.
    Eigen::Vector2d dir = Eigen::Vector2d::Zero();
    for (const auto& p : v) {
      if ((p - v[0]).head<2>().norm() > dir.norm()) dir = (p - v[0]).head<2>();
    }
    const double len0 = dir.norm();
    if (!(len0 > 0.0))
      param::fail(type, "inner_margin", margin, "0 for a polygon without extent", "m");
    dir /= len0;
    double tmin = std::numeric_limits<double>::infinity();
    double tmax = -tmin;
    for (const auto& p : v) {
      const double t = dir.dot((p - v[0]).head<2>());
      tmin = std::min(tmin, t);
      tmax = std::max(tmax, t);
    }
    const double len = tmax - tmin;
    if (!(len > 2.0 * margin)) {
      param::fail(type, "inner_margin", margin,
                  "< half the segment's length " + param::format_value(len), "m");
    }
    const double scale = (len - 2.0 * margin) / len;
    const double mid = 0.5 * (tmin + tmax);
    const Vector3d origin = v[0];
    for (auto& p : v) {
      const double t = dir.dot((p - origin).head<2>());
      p.head<2>() += ((mid + (t - mid) * scale) - t) * dir;
    }
    return;
  }
  const double orient = area2 > 0.0 ? 1.0 : -1.0;
  std::vector<Eigen::Vector2d> normal(n);  // inward unit normal of edge i (v_i -> v_i+1)
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d e = (v[(i + 1) % n] - v[i]).head<2>();
    const double len = e.norm();
    if (!(len > 1e-12 * extent)) {
      param::fail_text_at(type, "vertices", static_cast<long long>(i), vec(v[i]),
                          "distinct from the next vertex (not repeated)", "m");
    }
    normal[i] = orient * Eigen::Vector2d(-e.y(), e.x()) / len;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d e0 = (v[i] - v[(i + n - 1) % n]).head<2>();
    const Eigen::Vector2d e1 = (v[(i + 1) % n] - v[i]).head<2>();
    if (orient * cross2(e0, e1) < -1e-12 * extent * extent) {
      param::fail_text_at(type, "vertices", static_cast<long long>(i), vec(v[i]),
                          "a convex corner of the polygon (required with an inner margin)", "m");
    }
  }
  std::vector<Vector3d> out = v;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& n0 = normal[(i + n - 1) % n];
    const Eigen::Vector2d& n1 = normal[i];
    out[i].head<2>() += margin * (n0 + n1) / (1.0 + n0.dot(n1));
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d e = (v[(i + 1) % n] - v[i]).head<2>();
    const Eigen::Vector2d e2 = (out[(i + 1) % n] - out[i]).head<2>();
    if (!(e.dot(e2) > 0.0)) {
      param::fail(type, "inner_margin", margin,
                  "small enough to fit the polygon (edge " + std::to_string(i) + " vanishes)", "m");
    }
  }
  v = out;
}

}  // namespace detail
using namespace detail;

MCPC_INLINE Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxRidgesPerVertex> friction_pyramid(
    double mu, int ridges) {
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxRidgesPerVertex> out(3, ridges);
  for (int k = 0; k < ridges; ++k) {
    const double t = 2.0 * kPi * k / ridges;
    out.col(k) = Vector3d(mu * std::cos(t), mu * std::sin(t), 1.0);
  }
  return out;
}

MCPC_INLINE void Contact::append_pyramid(Contact& c, const Vector3d& p, const Matrix3d& frame,
                                         double mu, int ridges) {
  const auto rho = friction_pyramid(mu, ridges);
  const Eigen::Index first = c.local_.cols();
  c.local_.conservativeResize(6, first + ridges);
  for (int k = 0; k < ridges; ++k) {
    const Vector3d r = mcpc::detail::mat3_vec(frame, rho.col(k).data());
    c.local_.col(first + k) << r, p.cross(r);
  }
}

MCPC_COLD MCPC_INLINE void SurfaceContactParams::validate() const {
  const char* type = "SurfaceContactParams";
  check_common(type, capacity, vertices.size(), friction, ridges);
  for (std::size_t j = 0; j < vertices.size(); ++j) {
    if (!vertices[j].allFinite()) {
      param::fail_text_at(type, "vertices", static_cast<long long>(j), vec(vertices[j]), "finite",
                          "m");
    }
  }
  param::non_negative(type, "inner_margin", inner_margin, "m");
}

MCPC_COLD MCPC_INLINE void GraspContactParams::validate() const {
  const char* type = "GraspContactParams";
  check_common(type, capacity, vertices.size(), friction, ridges);
  for (std::size_t j = 0; j < vertices.size(); ++j) {
    const GraspVertex& gv = vertices[j];
    const std::string at = "vertices[" + std::to_string(j) + "]";
    if (!gv.position.allFinite()) {
      param::fail_text(type, (at + ".position").c_str(), vec(gv.position), "finite", "m");
    }
    if (!gv.rotation.allFinite()) {
      param::fail_text(type, (at + ".rotation").c_str(), "(a matrix with a non-finite entry)",
                       "finite");
    }
    const double orth =
        (mcpc::detail::mat3t_mat3(gv.rotation, gv.rotation) - Matrix3d::Identity()).norm();
    if (orth > 1e-6 || gv.rotation.determinant() < 0.0) {
      param::fail_text(type, (at + ".rotation").c_str(),
                       "(a matrix with |R^T R - I| = " + param::format_value(orth) + ")",
                       "a rotation (|R^T R - I| <= 1e-6, det > 0)");
    }
  }
}

MCPC_COLD MCPC_INLINE Contact Contact::surface(const SurfaceContactParams& params) {
  params.validate();
  std::vector<Vector3d> v = params.vertices;
  if (params.inner_margin > 0.0) shrink_polygon(v, params.inner_margin);

  Contact c;
  c.limb_ = params.limb;
  c.kind_ = ContactKind::kSurface;
  c.friction_ = params.friction;
  c.num_vertices_ = static_cast<int>(v.size());
  c.ridges_ = params.ridges;
  c.vertices_.resize(3, c.num_vertices_);
  c.local_.resize(6, 0);
  for (int j = 0; j < c.num_vertices_; ++j) {
    c.vertices_.col(j) = v[j];
    append_pyramid(c, v[j], Matrix3d::Identity(), params.friction, params.ridges);
  }
  c.local_rows_ = c.local_.transpose();
  c.set_pose(Matrix3d::Identity(), Vector3d::Zero());
  return c;
}

MCPC_COLD MCPC_INLINE Contact Contact::grasp(const GraspContactParams& params) {
  params.validate();
  Contact c;
  c.limb_ = params.limb;
  c.kind_ = ContactKind::kGrasp;
  c.friction_ = params.friction;
  c.num_vertices_ = static_cast<int>(params.vertices.size());
  c.ridges_ = params.ridges;
  c.vertices_.resize(3, c.num_vertices_);
  c.local_.resize(6, 0);
  for (int j = 0; j < c.num_vertices_; ++j) {
    c.vertices_.col(j) = params.vertices[j].position;
    append_pyramid(c, params.vertices[j].position, params.vertices[j].rotation, params.friction,
                   params.ridges);
  }
  c.local_rows_ = c.local_.transpose();
  c.set_pose(Matrix3d::Identity(), Vector3d::Zero());
  return c;
}

MCPC_INLINE bool Contact::set_pose(const Matrix3d& rotation, const Vector3d& position) noexcept {
  if (!position.allFinite() || !so3::is_rotation(rotation)) return false;  // NaN: not a rotation
  rotation_ = rotation;
  position_ = position;
  world_.resize(local_.cols(), 6);
  // Row i of the rotated forces (moments) is sum_k R_ik times row k of the local ones: each a
  // contiguous vector operation over the n generators.
  for (int h = 0; h < 6; h += 3) {
    for (int i = 0; i < 3; ++i) {
      world_.col(h + i) = rotation(i, 0) * local_rows_.col(h) +
                          rotation(i, 1) * local_rows_.col(h + 1) +
                          rotation(i, 2) * local_rows_.col(h + 2);
    }
  }
  return true;
}

MCPC_INLINE void Contact::world_generators(const Vector3d& moment_point,
                                           Eigen::Ref<Eigen::MatrixXd> out,
                                           [[maybe_unused]] bool simd) const noexcept {
  const Vector3d d = position_ - moment_point;  // moments + (p - c) x f
  const int n = static_cast<int>(world_.rows());
#if MCPC_AVX2
  if (simd && cpu_has_avx2_fma()) {
    shift_moments_to_columns_avx2(world_.data(), world_.outerStride(), n, d.data(), out.data(),
                                  out.outerStride());
    return;
  }
#endif
  shift_moments_to_columns(world_.data(), world_.outerStride(), n, d.data(), out.data(),
                           out.outerStride());
}

MCPC_INLINE void Contact::world_generators_transposed(const Vector3d& moment_point,
                                                      Eigen::Ref<Eigen::MatrixXd> out,
                                                      [[maybe_unused]] bool simd) const noexcept {
  const Vector3d d = position_ - moment_point;
  const int n = static_cast<int>(world_.rows());
#if MCPC_AVX2
  if (simd && cpu_has_avx2_fma()) {
    shift_moments_rows_avx2(world_.data(), world_.outerStride(), n, d.data(), out.data(),
                            out.outerStride());
    return;
  }
#endif
  shift_moments_rows(world_.data(), world_.outerStride(), n, d.data(), out.data(),
                     out.outerStride());
}

MCPC_INLINE Vector6d Contact::local_wrench(const Eigen::Ref<const Eigen::VectorXd>& lambda,
                                           [[maybe_unused]] bool simd) const noexcept {
  const int n = static_cast<int>(std::min<Eigen::Index>(local_.cols(), lambda.size()));
  Vector6d w;
#if MCPC_AVX2
  if (simd && cpu_has_avx2_fma()) {
    weighted_sum6_avx2(local_.data(), n, lambda.data(), w.data());
    return w;
  }
#endif
  weighted_sum6(local_.data(), n, lambda.data(), w.data());
  return w;
}

MCPC_INLINE Vector6d
Contact::world_wrench(const Eigen::Ref<const Eigen::VectorXd>& lambda) const noexcept {
  return local_to_world(local_wrench(lambda));
}

MCPC_INLINE Vector6d Contact::local_to_world(const Vector6d& local) const noexcept {
  return mcpc::detail::join6(mcpc::detail::mat3_vec(rotation_, local.data()),
                             mcpc::detail::mat3_vec(rotation_, local.data() + 3));
}

MCPC_INLINE Vector6d Contact::world_to_local(const Vector6d& world) const noexcept {
  return mcpc::detail::join6(mcpc::detail::mat3t_vec(rotation_, world.data()),
                             mcpc::detail::mat3t_vec(rotation_, world.data() + 3));
}

MCPC_INLINE double Contact::cone_distance(const Vector6d& local_wrench,
                                          NnlsSolver& solver) const noexcept {
  const int n = num_generators();
  if (n == 0 || solver.params().max_rows < 6 || solver.params().max_cols < n ||
      !local_wrench.allFinite()) {
    return std::numeric_limits<double>::infinity();
  }
  const NnlsResult r = solver.solve(local_, local_wrench, 0.0, false);
  if (r.status == NnlsStatus::kInvalidInput) return std::numeric_limits<double>::infinity();
  return std::sqrt(std::max(r.objective, 0.0));
}

MCPC_INLINE bool Contact::contains(const Vector6d& local_wrench, double tol) const {
  thread_local NnlsSolver solver(NnlsParams{6, kMaxContactGenerators, 0});
  return cone_distance(local_wrench, solver) <= tol;
}

}  // namespace mcpc::contact
