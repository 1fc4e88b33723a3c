// MuJoCo backend of the HAL (mcpc/mujoco/mujoco_robot.hpp).
#include "mcpc/mujoco/mujoco_robot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <set>
#include <stdexcept>
#include "mcpc/config/params.hpp"

namespace mcpc::sim {
namespace {

constexpr int kEnvironment = -1;  // geom_class_: not part of the robot
constexpr int kRobotOther = -2;   // geom_class_: robot geom not allowed to touch anything

using RowMatrix3 = Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>;

Vector3d vec3(const mjtNum* v) noexcept { return Vector3d(v[0], v[1], v[2]); }
Matrix3d mat3(const mjtNum* m) noexcept { return Eigen::Map<const RowMatrix3>(m); }

std::string quoted(const std::string& s) { return "'" + s + "'"; }

}  // namespace

void MujocoRobotParams::validate() const {
  constexpr const char* kOwner = "MujocoRobotParams";
  if (scene_path.empty() && scene_xml.empty()) {
    param::fail_text(kOwner, "scene_path", "\"\"", "a path when scene_xml is empty too");
  }
  param::positive(kOwner, "physics_dt", physics_dt, "s");
  param::positive(kOwner, "control_dt", control_dt, "s");
  const double ratio = control_dt / physics_dt;
  const double n = std::round(ratio);
  if (n < 1.0 || std::abs(ratio - n) > 1e-9 * ratio) {
    param::fail(kOwner, "physics_dt", physics_dt,
                "a divisor of control_dt = " + param::format_value(control_dt), "s");
  }
  if (joint_names.empty() || joint_names.size() > static_cast<std::size_t>(kMaxJoints)) {
    param::fail_int(kOwner, "joint_names.size()", static_cast<long long>(joint_names.size()),
                    "in [1, " + std::to_string(kMaxJoints) + "]");
  }
  std::set<std::string> seen;
  for (std::size_t j = 0; j < joint_names.size(); ++j) {
    if (joint_names[j].empty() || !seen.insert(joint_names[j]).second) {
      param::fail_text_at(kOwner, "joint_names", static_cast<long long>(j), quoted(joint_names[j]),
                          "non-empty and not repeated");
    }
  }
  if (imu_site.empty()) param::fail_text(kOwner, "imu_site", "''", "a site name");
  param::positive(kOwner, "mass_scale", mass_scale);
  HalLayout layout;
  layout.num_joints = static_cast<int>(joint_names.size());
  layout.ft_placement = ft_placement;
  layout.validate();
  imu_noise.validate();
  ft_noise.validate();
  encoder_noise.validate();
}

robot::Configuration GroundTruth::configuration() const {
  robot::Configuration q(num_joints);
  q.base_position = base_position;
  q.base_rotation = base_rotation;
  for (int j = 0; j < num_joints; ++j)
    q.joints(j) = joint_positions[static_cast<std::size_t>(j)];
  return q;
}

namespace {

// MuJoCo's default warning handler prints to stdout and appends to MUJOCO_LOG.TXT in the working
// folder; a tool whose stdout is JSON wants neither. This one prints to stderr only.
void warning_to_stderr(const char* message) {
  std::fprintf(stderr, "MuJoCo warning: %s\n", message);
}

}  // namespace

MujocoRobot::MujocoRobot(const MujocoRobotParams& params) : params_(params) {
  params_.validate();
  if (mju_user_warning == nullptr) mju_user_warning = &warning_to_stderr;
  load_model();
  try {
    map_model();
  } catch (...) {
    mj_deleteData(d_);
    mj_deleteModel(m_);
    throw;
  }
}

MujocoRobot::~MujocoRobot() {
  mj_deleteData(d_);
  mj_deleteModel(m_);
}

void MujocoRobot::load_model() {
  char error[1000] = "";
  if (!params_.scene_xml.empty()) {
    // MuJoCo 2.2 loads text only through a virtual file; naming it inside asset_dir makes MuJoCo
    // resolve the relative includes and assets of the text against asset_dir.
    source_ = "<scene_xml>";
    const char* name = "mcpc_scene_from_text.xml";
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const int size = static_cast<int>(params_.scene_xml.size());
    if (mj_makeEmptyFileVFS(vfs.get(), name, size) != 0) {
      throw std::runtime_error("MujocoRobot: cannot create the virtual scene file");
    }
    const int index = mj_findFileVFS(vfs.get(), name);
    std::memcpy(vfs->filedata[index], params_.scene_xml.data(), params_.scene_xml.size());
    const std::string path = params_.asset_dir + "/" + name;
    m_ = mj_loadXML(path.c_str(), vfs.get(), error, sizeof(error));
    mj_deleteVFS(vfs.get());
  } else {
    source_ = params_.scene_path;
    m_ = mj_loadXML(params_.scene_path.c_str(), nullptr, error, sizeof(error));
  }
  if (!m_) throw std::runtime_error("MujocoRobot: cannot load " + source_ + ": " + error);
  d_ = mj_makeData(m_);
  if (!d_) {
    mj_deleteModel(m_);
    throw std::runtime_error("MujocoRobot: mj_makeData failed for " + source_);
  }
}

void MujocoRobot::map_model() {
  const std::string in = " in " + source_;
  const int nj = static_cast<int>(params_.joint_names.size());
  joint_qpos_.resize(static_cast<std::size_t>(nj));
  joint_dof_.resize(static_cast<std::size_t>(nj));
  actuator_.resize(static_cast<std::size_t>(nj));
  for (int j = 0; j < nj; ++j) {
    const std::string& name = params_.joint_names[static_cast<std::size_t>(j)];
    const int jid = mj_name2id(m_, mjOBJ_JOINT, name.c_str());
    if (jid < 0)
      throw std::invalid_argument("MujocoRobot: joint " + quoted(name) + " not found" + in);
    if (m_->jnt_type[jid] != mjJNT_HINGE && m_->jnt_type[jid] != mjJNT_SLIDE) {
      throw std::invalid_argument("MujocoRobot: joint " + quoted(name) +
                                  " is not a hinge or slide joint" + in);
    }
    const int root = m_->body_rootid[m_->jnt_bodyid[jid]];
    if (j == 0) root_body_ = root;
    if (root != root_body_) {
      throw std::invalid_argument("MujocoRobot: joint " + quoted(name) +
                                  " belongs to another body tree than joint " +
                                  quoted(params_.joint_names[0]) + in);
    }
    const int a = mj_name2id(m_, mjOBJ_ACTUATOR, name.c_str());
    if (a < 0) {
      throw std::invalid_argument("MujocoRobot: no actuator named " + quoted(name) + in);
    }
    const mjtNum kp = m_->actuator_gainprm[a * mjNGAIN];
    const mjtNum* bias = m_->actuator_biasprm + a * mjNBIAS;
    const bool position_servo =
        m_->actuator_trntype[a] == mjTRN_JOINT && m_->actuator_trnid[2 * a] == jid &&
        m_->actuator_dyntype[a] == mjDYN_NONE && m_->actuator_gaintype[a] == mjGAIN_FIXED &&
        m_->actuator_biastype[a] == mjBIAS_AFFINE && kp > 0.0 && bias[0] == 0.0 &&
        std::abs(bias[1] + kp) <= 1e-9 * kp;
    if (!position_servo) {
      throw std::invalid_argument("MujocoRobot: actuator " + quoted(name) +
                                  " is not a position servo of joint " + quoted(name) +
                                  " (general, gain kp, affine bias 0 -kp -kd)" + in);
    }
    joint_qpos_[static_cast<std::size_t>(j)] = m_->jnt_qposadr[jid];
    joint_dof_[static_cast<std::size_t>(j)] = m_->jnt_dofadr[jid];
    actuator_[static_cast<std::size_t>(j)] = a;
  }
  const int first_joint = m_->body_jntadr[root_body_];
  if (m_->body_jntnum[root_body_] < 1 || m_->jnt_type[first_joint] != mjJNT_FREE) {
    throw std::invalid_argument("MujocoRobot: the robot's root body " +
                                quoted(mj_id2name(m_, mjOBJ_BODY, root_body_)
                                           ? mj_id2name(m_, mjOBJ_BODY, root_body_)
                                           : "?") +
                                " has no free joint" + in);
  }
  root_qpos_ = m_->jnt_qposadr[first_joint];
  root_dof_ = m_->jnt_dofadr[first_joint];

  auto find_sensor = [&](int type, int site, const std::string& what,
                         const std::string& site_name) {
    for (int s = 0; s < m_->nsensor; ++s) {
      if (m_->sensor_type[s] == type && m_->sensor_objtype[s] == mjOBJ_SITE &&
          m_->sensor_objid[s] == site && m_->sensor_refid[s] < 0) {
        return m_->sensor_adr[s];
      }
    }
    throw std::invalid_argument("MujocoRobot: no " + what + " sensor on site " + quoted(site_name) +
                                in);
  };
  auto find_robot_site = [&](const std::string& name) {
    const int site = mj_name2id(m_, mjOBJ_SITE, name.c_str());
    if (site < 0)
      throw std::invalid_argument("MujocoRobot: site " + quoted(name) + " not found" + in);
    if (m_->body_rootid[m_->site_bodyid[site]] != root_body_) {
      throw std::invalid_argument("MujocoRobot: site " + quoted(name) + " is not on the robot" +
                                  in);
    }
    return site;
  };
  for (std::size_t l = 0; l < ft_site_.size(); ++l) {
    const std::string& name = params_.ft_sites[l];
    ft_site_[l] = force_adr_[l] = torque_adr_[l] = -1;  // "": no sensor, the reading stays zero
    ft_body_[l] = root_body_;
    if (name.empty()) continue;
    ft_site_[l] = find_robot_site(name);
    ft_body_[l] = m_->site_bodyid[ft_site_[l]];
    force_adr_[l] = find_sensor(mjSENS_FORCE, ft_site_[l], "force", name);
    torque_adr_[l] = find_sensor(mjSENS_TORQUE, ft_site_[l], "torque", name);
  }
  imu_site_ = find_robot_site(params_.imu_site);
  imu_quat_adr_ = find_sensor(mjSENS_FRAMEQUAT, imu_site_, "framequat", params_.imu_site);
  gyro_adr_ = find_sensor(mjSENS_GYRO, imu_site_, "gyro", params_.imu_site);
  acc_adr_ = find_sensor(mjSENS_ACCELEROMETER, imu_site_, "accelerometer", params_.imu_site);

  geom_class_.assign(static_cast<std::size_t>(m_->ngeom), kEnvironment);
  for (int g = 0; g < m_->ngeom; ++g) {
    if (m_->body_rootid[m_->geom_bodyid[g]] == root_body_) {
      geom_class_[static_cast<std::size_t>(g)] = kRobotOther;
    }
  }
  geom_contype_.assign(m_->geom_contype, m_->geom_contype + m_->ngeom);
  geom_conaffinity_.assign(m_->geom_conaffinity, m_->geom_conaffinity + m_->ngeom);
  for (std::size_t l = 0; l < params_.limb_geoms.size(); ++l) {
    for (const std::string& name : params_.limb_geoms[l]) {
      const int g = mj_name2id(m_, mjOBJ_GEOM, name.c_str());
      if (g < 0)
        throw std::invalid_argument("MujocoRobot: geom " + quoted(name) + " not found" + in);
      if (geom_class_[static_cast<std::size_t>(g)] != kRobotOther) {
        throw std::invalid_argument("MujocoRobot: geom " + quoted(name) +
                                    " is not a robot geom or is listed twice" + in);
      }
      geom_class_[static_cast<std::size_t>(g)] = static_cast<int>(l);
    }
    limb_body_[l] =
        params_.limb_geoms[l].empty()
            ? root_body_
            : m_->geom_bodyid[mj_name2id(m_, mjOBJ_GEOM, params_.limb_geoms[l][0].c_str())];
  }

  // Grasp welds: weld or connect equalities whose body1 carries a limb geom (the hand) belong to
  // that limb; the second connect of a hinge (the first one's name + kGraspHingeSuffix) is
  // addressed through the first.
  weld_limb_.assign(static_cast<std::size_t>(m_->neq), -1);
  weld_partner_.assign(static_cast<std::size_t>(m_->neq), -1);
  for (int e = 0; e < m_->neq; ++e) {
    if (m_->eq_type[e] != mjEQ_WELD && m_->eq_type[e] != mjEQ_CONNECT) continue;
    for (int g = 0; g < m_->ngeom; ++g) {
      const int l = geom_class_[static_cast<std::size_t>(g)];
      if (l >= 0 && m_->geom_bodyid[g] == m_->eq_obj1id[e])
        weld_limb_[static_cast<std::size_t>(e)] = l;
    }
  }
  for (int e = 0; e < m_->neq; ++e) {
    if (m_->eq_type[e] != mjEQ_CONNECT || weld_limb_[static_cast<std::size_t>(e)] < 0) continue;
    const char* name = mj_id2name(m_, mjOBJ_EQUALITY, e);
    if (name == nullptr) continue;
    const int b = mj_name2id(m_, mjOBJ_EQUALITY, (std::string(name) + kGraspHingeSuffix).c_str());
    if (b < 0 || b == e || m_->eq_type[b] != mjEQ_CONNECT || m_->eq_obj1id[b] != m_->eq_obj1id[e] ||
        m_->eq_obj2id[b] != m_->eq_obj2id[e]) {
      continue;
    }
    weld_partner_[static_cast<std::size_t>(e)] = b;
    weld_limb_[static_cast<std::size_t>(b)] = -1;
  }
  efc_work_.assign(static_cast<std::size_t>(std::max(1, m_->njmax)), 0.0);
  qfrc_work_.assign(static_cast<std::size_t>(m_->nv), 0.0);

  // Physics options and the mass model.
  m_->opt.timestep = params_.physics_dt;
  substeps_ = static_cast<int>(std::lround(params_.control_dt / params_.physics_dt));
  if (params_.mass_scale != 1.0) {
    for (int b = 1; b < m_->nbody; ++b) {
      if (m_->body_rootid[b] != root_body_) continue;
      m_->body_mass[b] *= params_.mass_scale;
      for (int k = 0; k < 3; ++k)
        m_->body_inertia[3 * b + k] *= params_.mass_scale;
    }
    mj_setConst(m_, d_);  // subtree masses, invweight0, ... from the new masses
  }

  layout_.num_joints = nj;
  layout_.num_limbs = kNumStandardLimbs;
  layout_.ft_placement = params_.ft_placement;
  layout_.validate();
  command_ = JointCommands(layout_);
  truth_.num_joints = nj;
  truth_.sensors = SensorReadings(layout_);
  noise_ = std::make_unique<SensorNoiseModel>(layout_, params_.imu_noise, params_.ft_noise,
                                              params_.encoder_noise, params_.seed);

  // Initial state: the model's qpos0 at rest, servos holding it.
  mj_resetData(m_, d_);
  for (int j = 0; j < nj; ++j) {
    const auto i = static_cast<std::size_t>(j);
    command_.positions[i] = d_->qpos[joint_qpos_[i]];
    d_->ctrl[actuator_[i]] = command_.positions[i];
  }
  mj_forward(m_, d_);
  forward_valid_ = true;
  update_truth_and_sample();
  noise_->reset(truth_.sensors);
}

HalStatus MujocoRobot::read(SensorReadings& out) noexcept {
  noise_->latest(out);
  return HalStatus::kOk;
}

HalStatus MujocoRobot::write(const JointCommands& cmd) noexcept {
  if (cmd.num_joints != layout_.num_joints) return HalStatus::kInvalidCommand;
  for (int j = 0; j < cmd.num_joints; ++j) {
    if (!std::isfinite(cmd.positions[static_cast<std::size_t>(j)])) {
      return HalStatus::kInvalidCommand;
    }
  }
  command_ = cmd;
  return HalStatus::kOk;
}

void MujocoRobot::physics_step(bool first) noexcept {
  const bool external = d_->time < ext_until_;
  for (int k = 0; k < 3; ++k) {
    d_->xfrc_applied[6 * root_body_ + k] = external ? ext_force_(k) : 0.0;
    d_->xfrc_applied[6 * root_body_ + 3 + k] = external ? ext_torque_(k) : 0.0;
  }
  if (hook_) {
    hook_(m_, d_, hook_user_);
    forward_valid_ = false;  // the hook may move mocap bodies (position stage)
  }
  // After mj_forward at this state only the acceleration stage depends on the new ctrl and
  // xfrc_applied: mj_step2 recomputes it and integrates (supported for Euler only).
  if (first && forward_valid_ && m_->opt.integrator == mjINT_EULER) {
    mj_step2(m_, d_);
  } else {
    mj_step(m_, d_);
  }
  forward_valid_ = false;
}

void MujocoRobot::advance() noexcept {
  for (int j = 0; j < layout_.num_joints; ++j) {
    const auto i = static_cast<std::size_t>(j);
    d_->ctrl[actuator_[i]] = command_.positions[i];
  }
  for (int s = 0; s < substeps_; ++s)
    physics_step(s == 0);
  mj_forward(m_, d_);  // readings and contacts of the state being reported
  forward_valid_ = true;
  update_truth_and_sample();
  noise_->push(truth_.sensors);
}

void MujocoRobot::reset(const robot::Configuration& q) {
  if (q.joints.size() != layout_.num_joints) {
    throw std::invalid_argument("MujocoRobot::reset: configuration has " +
                                std::to_string(q.joints.size()) + " joints, the robot " +
                                std::to_string(layout_.num_joints));
  }
  if (!q.base_position.allFinite() || !q.base_rotation.allFinite() || !q.joints.allFinite()) {
    throw std::invalid_argument("MujocoRobot::reset: configuration is not finite");
  }
  mj_resetData(m_, d_);
  for (int g = 0; g < m_->ngeom; ++g) {  // every geom collides as loaded
    m_->geom_contype[g] = geom_contype_[static_cast<std::size_t>(g)];
    m_->geom_conaffinity[g] = geom_conaffinity_[static_cast<std::size_t>(g)];
  }
  for (int e = 0; e < m_->neq; ++e) {  // grasps start released (eq_active lives in the model)
    if (weld_limb_[static_cast<std::size_t>(e)] < 0) continue;
    m_->eq_active[e] = 0;
    const int b = weld_partner_[static_cast<std::size_t>(e)];
    if (b >= 0) m_->eq_active[b] = 0;
  }
  const Eigen::Quaterniond quat = Eigen::Quaterniond(q.base_rotation).normalized();
  for (int k = 0; k < 3; ++k)
    d_->qpos[root_qpos_ + k] = q.base_position(k);
  d_->qpos[root_qpos_ + 3] = quat.w();
  d_->qpos[root_qpos_ + 4] = quat.x();
  d_->qpos[root_qpos_ + 5] = quat.y();
  d_->qpos[root_qpos_ + 6] = quat.z();
  for (int j = 0; j < layout_.num_joints; ++j) {
    const auto i = static_cast<std::size_t>(j);
    d_->qpos[joint_qpos_[i]] = q.joints(j);
    command_.positions[i] = q.joints(j);
    d_->ctrl[actuator_[i]] = q.joints(j);
  }
  command_.stamp = 0.0;
  ext_until_ = -1.0;
  if (hook_) hook_(m_, d_, hook_user_);
  mj_forward(m_, d_);
  forward_valid_ = true;
  update_truth_and_sample();
  noise_->reset(truth_.sensors);
}

void MujocoRobot::apply_push(const Vector3d& dv_world) noexcept {
  for (int k = 0; k < 3; ++k)
    d_->qvel[root_dof_ + k] += dv_world(k);
  mj_forward(m_, d_);
  forward_valid_ = true;
  update_truth_and_sample();
}

void MujocoRobot::set_external_wrench(const Vector3d& force, const Vector3d& torque,
                                      double duration) noexcept {
  ext_force_ = force;
  ext_torque_ = torque;
  ext_until_ = std::isfinite(duration) && duration > 0.0 ? d_->time + duration : -1.0;
}

double MujocoRobot::time() const noexcept { return d_->time; }

void MujocoRobot::update_truth_and_sample() noexcept {
  GroundTruth& t = truth_;
  t.time = d_->time;
  t.total_mass = m_->body_subtreemass[root_body_];
  // The state itself (qpos), not a derived quantity: mcpc's FK of it reproduces the readings.
  const mjtNum* quat = d_->qpos + root_qpos_ + 3;
  t.base_position = vec3(d_->qpos + root_qpos_);
  t.base_rotation =
      Eigen::Quaterniond(quat[0], quat[1], quat[2], quat[3]).normalized().toRotationMatrix();
  t.base_linear_velocity = vec3(d_->qvel + root_dof_);
  t.base_angular_velocity = t.base_rotation * vec3(d_->qvel + root_dof_ + 3);
  mj_subtreeVel(m_, d_);
  t.com = vec3(d_->subtree_com + 3 * root_body_);
  t.com_velocity = vec3(d_->subtree_linvel + 3 * root_body_);
  t.angular_momentum = vec3(d_->subtree_angmom + 3 * root_body_);
  for (int j = 0; j < layout_.num_joints; ++j) {
    const auto i = static_cast<std::size_t>(j);
    t.joint_positions[i] = d_->qpos[joint_qpos_[i]];
    t.joint_velocities[i] = d_->qvel[joint_dof_[i]];
  }

  // Contacts: mj_contactForce gives the force of geom1 on geom2 in the contact frame (rows of
  // contact.frame are the normal, pointing from geom1 to geom2, and the two tangents).
  for (auto& w : t.limb_contact_wrench)
    w.setZero();
  t.limb_contacts.fill(0);
  t.foreign_contacts = 0;
  t.first_foreign_geom = t.first_foreign_other = "";
  t.first_foreign_self = false;
  for (int c = 0; c < d_->ncon; ++c) {
    const mjContact& con = d_->contact[c];
    if (con.efc_address < 0) continue;  // excluded, not in the constraint problem
    const int c1 = geom_class_[static_cast<std::size_t>(con.geom1)];
    const int c2 = geom_class_[static_cast<std::size_t>(con.geom2)];
    if (c1 == kEnvironment && c2 == kEnvironment) continue;
    if (c1 != kEnvironment && c2 != kEnvironment) {  // self contact
      if (t.foreign_contacts++ == 0) {
        t.first_foreign_geom = m_->names + m_->name_geomadr[con.geom1];
        t.first_foreign_other = m_->names + m_->name_geomadr[con.geom2];
        t.first_foreign_self = true;
      }
      continue;
    }
    const bool robot_is_2 = c2 != kEnvironment;
    const int limb = robot_is_2 ? c2 : c1;
    const int robot_geom = robot_is_2 ? con.geom2 : con.geom1;
    if (limb < 0) {
      if (t.foreign_contacts++ == 0) {
        t.first_foreign_geom = m_->names + m_->name_geomadr[robot_geom];
        t.first_foreign_other = m_->names + m_->name_geomadr[robot_is_2 ? con.geom1 : con.geom2];
      }
      continue;
    }
    mjtNum local[6];
    mj_contactForce(m_, d_, c, local);
    const Matrix3d frame_t = mat3(con.frame).transpose();  // columns: normal, tangent 1, 2
    const double sign = robot_is_2 ? 1.0 : -1.0;
    const Vector3d f = sign * (frame_t * vec3(local));
    const Vector3d n = sign * (frame_t * vec3(local + 3));
    const Vector3d site = limb_point(limb);
    Vector6d& w = t.limb_contact_wrench[static_cast<std::size_t>(limb)];
    w.head<3>() += f;
    w.tail<3>() += n + (vec3(con.pos) - site).cross(f);
    ++t.limb_contacts[static_cast<std::size_t>(limb)];
  }
  // Engaged grasp welds: their wrench on the hand counts as that limb's environment wrench.
  for (auto& w : t.limb_grasp_wrench)
    w.setZero();
  t.limb_grasps.fill(0);
  for (int e = 0; e < m_->neq; ++e) {
    const int limb = weld_limb_[static_cast<std::size_t>(e)];
    if (limb < 0 || !m_->eq_active[e]) continue;
    const Vector6d w = weld_wrench(e);
    const auto li = static_cast<std::size_t>(limb);
    t.limb_grasp_wrench[li] += w;
    t.limb_contact_wrench[li] += w;
    ++t.limb_grasps[li];
  }
  t.physics_warnings = 0;
  for (int i = 0; i < mjNWARNING; ++i)
    t.physics_warnings += d_->warning[i].number;

  // Noise-free sample.
  SensorReadings& s = t.sensors;
  s.stamp = d_->time;
  for (int j = 0; j < layout_.num_joints; ++j) {
    const auto i = static_cast<std::size_t>(j);
    s.joint_positions[i] = t.joint_positions[i];
  }
  for (std::size_t l = 0; l < ft_site_.size(); ++l) {
    if (force_adr_[l] < 0) continue;
    s.ft[l].force = -vec3(d_->sensordata + force_adr_[l]);    // HAL = -(parent on child)
    s.ft[l].moment = -vec3(d_->sensordata + torque_adr_[l]);  // same cut, same point
  }
  const mjtNum* q = d_->sensordata + imu_quat_adr_;
  s.imu.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  s.imu.angular_velocity = vec3(d_->sensordata + gyro_adr_);
  s.imu.linear_acceleration = vec3(d_->sensordata + acc_adr_);
}

Vector3d MujocoRobot::limb_point(int limb) const noexcept {
  const int site = ft_site_[static_cast<std::size_t>(limb)];
  if (site >= 0) return vec3(d_->site_xpos + 3 * site);
  return vec3(d_->xpos + 3 * limb_body_[static_cast<std::size_t>(limb)]);
}

int MujocoRobot::find_weld(const std::string& name) const noexcept {
  const int e = mj_name2id(m_, mjOBJ_EQUALITY, name.c_str());
  return e >= 0 && weld_limb_[static_cast<std::size_t>(e)] >= 0 ? e : -1;
}

int MujocoRobot::weld_limb(int eq) const noexcept {
  return eq >= 0 && eq < m_->neq ? weld_limb_[static_cast<std::size_t>(eq)] : -1;
}

bool MujocoRobot::weld_active(int eq) const noexcept {
  return weld_limb(eq) >= 0 && m_->eq_active[eq] != 0;
}

bool MujocoRobot::weld_is_hinge(int eq) const noexcept {
  return weld_limb(eq) >= 0 && m_->eq_type[eq] == mjEQ_CONNECT;
}

bool MujocoRobot::engage_weld(int eq, const Vector3d& point, const Vector3d& axis,
                              double half_width) noexcept {
  if (!weld_is_hinge(eq)) return engage_weld(eq);
  const double n = axis.norm();
  if (!point.allFinite() || !std::isfinite(n) || !(n > 0.0) || !(half_width > 0.0) ||
      !std::isfinite(half_width)) {
    return false;
  }
  // Connect (MuJoCo 2.2 eq_data: anchor in body1's frame [3], the same point in body2's frame
  // [3]): each anchor is written where it is now in both bodies, so engaging moves nothing.
  const int b1 = m_->eq_obj1id[eq], b2 = m_->eq_obj2id[eq];
  const int pair[2] = {eq, weld_partner_[static_cast<std::size_t>(eq)]};
  for (int k = 0; k < 2; ++k) {
    if (pair[k] < 0) continue;
    const Vector3d a = point + (k == 0 ? half_width : -half_width) / n * axis;
    mjtNum* data = m_->eq_data + mjNEQDATA * pair[k];
    for (int j = 0; j < 2; ++j) {
      const int b = j == 0 ? b1 : b2;
      mjtNum dp[3] = {a(0) - d_->xpos[3 * b], a(1) - d_->xpos[3 * b + 1],
                      a(2) - d_->xpos[3 * b + 2]};
      mju_rotVecMatT(data + 3 * j, dp, d_->xmat + 9 * b);
    }
    m_->eq_active[pair[k]] = 1;
  }
  mj_forward(m_, d_);  // the constraint set changed
  forward_valid_ = true;
  update_truth_and_sample();
  return true;
}

bool MujocoRobot::engage_weld(int eq) noexcept {
  if (weld_limb(eq) < 0 || m_->eq_type[eq] != mjEQ_WELD) return false;
  // relpose = pose of body2 in body1's frame now (MuJoCo 2.2 weld eq_data: anchor[3], relpose
  // position[3], relpose quaternion[4], torque scale): the weld holds the hand where it is, so
  // engaging moves nothing.
  const int b1 = m_->eq_obj1id[eq], b2 = m_->eq_obj2id[eq];
  mjtNum dp[3], q1inv[4], rel[3], rq[4];
  mju_sub3(dp, d_->xpos + 3 * b2, d_->xpos + 3 * b1);
  mju_negQuat(q1inv, d_->xquat + 4 * b1);
  mju_rotVecQuat(rel, dp, q1inv);
  mju_mulQuat(rq, q1inv, d_->xquat + 4 * b2);
  mjtNum* data = m_->eq_data + mjNEQDATA * eq;
  mju_zero3(data);
  mju_copy3(data + 3, rel);
  mju_copy4(data + 6, rq);
  m_->eq_active[eq] = 1;
  mj_forward(m_, d_);  // the constraint set changed
  forward_valid_ = true;
  update_truth_and_sample();
  return true;
}

void MujocoRobot::release_weld(int eq) noexcept {
  if (weld_limb(eq) < 0 || !m_->eq_active[eq]) return;
  m_->eq_active[eq] = 0;
  const int b = weld_partner_[static_cast<std::size_t>(eq)];
  if (b >= 0) m_->eq_active[b] = 0;
  mj_forward(m_, d_);
  forward_valid_ = true;
  update_truth_and_sample();
}

Vector6d MujocoRobot::weld_wrench(int eq) const noexcept {
  Vector6d w = Vector6d::Zero();
  if (!weld_active(eq)) return w;
  // Generalized force of this weld's rows, J^T f; on the free joint's dofs it is the wrench on
  // the robot: translation rows = the force (world), rotation rows = R_b^T (moment about the base
  // origin) in the base frame (MuJoCo's free-joint angular velocity is local).
  std::fill(efc_work_.begin(), efc_work_.end(), 0.0);
  bool any = false;
  const int partner = weld_partner_[static_cast<std::size_t>(eq)];
  for (int r = 0; r < d_->nefc; ++r) {
    if (d_->efc_type[r] == mjCNSTR_EQUALITY && (d_->efc_id[r] == eq || d_->efc_id[r] == partner)) {
      efc_work_[static_cast<std::size_t>(r)] = d_->efc_force[r];
      any = true;
    }
  }
  if (!any) return w;
  mj_mulJacTVec(m_, d_, qfrc_work_.data(), efc_work_.data());
  const Vector3d f(qfrc_work_[static_cast<std::size_t>(root_dof_)],
                   qfrc_work_[static_cast<std::size_t>(root_dof_ + 1)],
                   qfrc_work_[static_cast<std::size_t>(root_dof_ + 2)]);
  const Vector3d tau_b(qfrc_work_[static_cast<std::size_t>(root_dof_ + 3)],
                       qfrc_work_[static_cast<std::size_t>(root_dof_ + 4)],
                       qfrc_work_[static_cast<std::size_t>(root_dof_ + 5)]);
  const mjtNum* quat = d_->qpos + root_qpos_ + 3;
  const Matrix3d r_b =
      Eigen::Quaterniond(quat[0], quat[1], quat[2], quat[3]).normalized().toRotationMatrix();
  const Vector3d p_b = vec3(d_->qpos + root_qpos_);
  const int limb = weld_limb_[static_cast<std::size_t>(eq)];
  const Vector3d site = limb_point(limb);
  w.head<3>() = f;
  w.tail<3>() = r_b * tau_b - (site - p_b).cross(f);  // moment about the limb's F/T site
  return w;
}

bool MujocoRobot::set_environment_geom_collides(int geom, bool collides) noexcept {
  if (geom < 0 || geom >= m_->ngeom || geom_class_[static_cast<std::size_t>(geom)] != kEnvironment)
    return false;
  const auto g = static_cast<std::size_t>(geom);
  m_->geom_contype[geom] = collides ? geom_contype_[g] : 0;
  m_->geom_conaffinity[geom] = collides ? geom_conaffinity_[g] : 0;
  return true;
}

double MujocoRobot::limb_clearance(int limb, int geom) const noexcept {
  double clearance = std::numeric_limits<double>::infinity();
  if (geom < 0 || geom >= m_->ngeom) return clearance;
  const Vector3d centre = vec3(d_->geom_xpos + 3 * geom);
  // A capsule's axis is its local z, half length size[1]; another geom is its bounding sphere.
  const bool capsule = m_->geom_type[geom] == mjGEOM_CAPSULE;
  const Vector3d axis(d_->geom_xmat[9 * geom + 2], d_->geom_xmat[9 * geom + 5],
                      d_->geom_xmat[9 * geom + 8]);
  const double half = capsule ? m_->geom_size[3 * geom + 1] : 0.0;
  const double radius = capsule ? m_->geom_size[3 * geom] : m_->geom_rbound[geom];
  for (int g = 0; g < m_->ngeom; ++g) {
    if (geom_class_[static_cast<std::size_t>(g)] != limb) continue;
    const Vector3d p = vec3(d_->geom_xpos + 3 * g) - centre;
    const double s = std::clamp(p.dot(axis), -half, half);
    clearance = std::min(clearance, (p - s * axis).norm() - radius - m_->geom_rbound[g]);
  }
  return clearance;
}

int MujocoRobot::keyframe_id(const std::string& key) const {
  const int id = mj_name2id(m_, mjOBJ_KEY, key.c_str());
  if (id < 0)
    throw std::invalid_argument("MujocoRobot: keyframe " + quoted(key) + " not found in " +
                                source_);
  return id;
}

robot::Configuration MujocoRobot::keyframe_configuration(const std::string& key) const {
  const mjtNum* qpos = m_->key_qpos + keyframe_id(key) * m_->nq;
  robot::Configuration q(layout_.num_joints);
  q.base_position = vec3(qpos + root_qpos_);
  const mjtNum* w = qpos + root_qpos_ + 3;
  q.base_rotation = Eigen::Quaterniond(w[0], w[1], w[2], w[3]).normalized().toRotationMatrix();
  for (int j = 0; j < layout_.num_joints; ++j)
    q.joints(j) = qpos[joint_qpos_[static_cast<std::size_t>(j)]];
  return q;
}

JointCommands MujocoRobot::keyframe_command(const std::string& key) const {
  const mjtNum* ctrl = m_->key_ctrl + keyframe_id(key) * m_->nu;
  JointCommands cmd(layout_);
  for (int j = 0; j < layout_.num_joints; ++j) {
    const auto i = static_cast<std::size_t>(j);
    cmd.positions[i] = ctrl[actuator_[i]];
  }
  return cmd;
}

std::string MujocoRobot::last_warning() const {
  for (int i = 0; i < mjNWARNING; ++i) {
    if (d_->warning[i].number > 0) return mju_warningText(i, d_->warning[i].lastinfo);
  }
  return "";
}

}  // namespace mcpc::sim
