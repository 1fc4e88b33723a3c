// Test helper: the humanoid's MJCF loaded in MuJoCo, with the mapping between mcpc's
// configuration / velocity and MuJoCo's qpos / qvel.
//
// MuJoCo's free joint: qpos = [p_b; quat (w, x, y, z)], qvel = [pdot_b (world); omega (BASE
// frame)]. mcpc: v = [pdot_b (world); omega (WORLD)], so omega_mj = R_b^T omega and a Jacobian
// column block for the base angular velocity converts as J_mcpc(:, 3:6) = J_mj(:, 3:6) R_b^T.
#pragma once

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/robot/configuration.hpp"
#include "mcpc/robot/robot_model.hpp"

namespace mcpc::test {

class MujocoModel {
 public:
  MujocoModel(const std::string& path, const robot::RobotModel& model) : model_(&model) {
    char err[1000] = "";
    m_ = mj_loadXML(path.c_str(), nullptr, err, sizeof(err));
    if (!m_) throw std::runtime_error(std::string("mj_loadXML: ") + err);
    d_ = mj_makeData(m_);
    for (int j = 0; j < model.num_joints(); ++j) {
      const int id = mj_name2id(m_, mjOBJ_JOINT, model.joint(j).name.c_str());
      if (id < 0) throw std::runtime_error("joint missing in MJCF: " + model.joint(j).name);
      qpos_adr_.push_back(m_->jnt_qposadr[id]);
      dof_adr_.push_back(m_->jnt_dofadr[id]);
    }
  }
  ~MujocoModel() {
    mj_deleteData(d_);
    mj_deleteModel(m_);
  }
  MujocoModel(const MujocoModel&) = delete;
  MujocoModel& operator=(const MujocoModel&) = delete;

  const mjModel* m() const { return m_; }
  mjData* d() const { return d_; }

  /// Writes q (and v if given) into qpos / qvel and runs MuJoCo's position (and velocity) stages.
  void set(const robot::Configuration& q, const Eigen::VectorXd* v = nullptr) {
    for (int k = 0; k < 3; ++k)
      d_->qpos[k] = q.base_position(k);
    const Eigen::Quaterniond quat(q.base_rotation);
    d_->qpos[3] = quat.w();
    d_->qpos[4] = quat.x();
    d_->qpos[5] = quat.y();
    d_->qpos[6] = quat.z();
    for (std::size_t j = 0; j < qpos_adr_.size(); ++j) {
      d_->qpos[qpos_adr_[j]] = q.joints(static_cast<Eigen::Index>(j));
    }
    mju_zero(d_->qvel, m_->nv);
    if (v) {
      const Vector3d w_local = q.base_rotation.transpose() * v->segment<3>(3);
      for (int k = 0; k < 3; ++k) {
        d_->qvel[k] = (*v)(k);
        d_->qvel[3 + k] = w_local(k);
      }
      for (std::size_t j = 0; j < dof_adr_.size(); ++j) {
        d_->qvel[dof_adr_[j]] = (*v)(robot::kBaseDof + static_cast<Eigen::Index>(j));
      }
    }
    mj_forward(m_, d_);
  }

  /// Converts a MuJoCo Jacobian (rows x nv, row-major) into mcpc's velocity coordinates.
  Eigen::MatrixXd to_mcpc(const std::vector<mjtNum>& jac_mj, int rows,
                          const robot::Configuration& q) const {
    Eigen::MatrixXd jm(rows, m_->nv);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < m_->nv; ++c)
        jm(r, c) = jac_mj[static_cast<std::size_t>(r * m_->nv + c)];
    }
    Eigen::MatrixXd out(rows, model_->num_velocities());
    out.leftCols<3>() = jm.leftCols<3>();
    out.middleCols<3>(3) = jm.middleCols<3>(3) * q.base_rotation.transpose();
    for (std::size_t j = 0; j < dof_adr_.size(); ++j) {
      out.col(robot::kBaseDof + static_cast<Eigen::Index>(j)) = jm.col(dof_adr_[j]);
    }
    return out;
  }

 private:
  const robot::RobotModel* model_;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  std::vector<int> qpos_adr_;
  std::vector<int> dof_adr_;
};

}  // namespace mcpc::test
