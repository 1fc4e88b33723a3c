#include "mcpc/mujoco/replay.hpp"

#include <mujoco/mujoco.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "mcpc/config/params.hpp"
#include "mcpc/hal/limb.hpp"

#ifndef MCPC_VIEWER_DIRS
#define MCPC_VIEWER_DIRS ""
#endif

namespace mcpc::sim {

namespace {

robot::Pose mujoco_pose(const mjtNum* pos, const mjtNum* mat) {
  robot::Pose p;
  for (int r = 0; r < 3; ++r) {
    p.position(r) = pos[r];
    for (int c = 0; c < 3; ++c)
      p.rotation(r, c) = mat[3 * r + c];
  }
  return p;
}

const char* geom_type_name(int type) {
  switch (type) {
    case mjGEOM_PLANE:
      return "plane";
    case mjGEOM_SPHERE:
      return "sphere";
    case mjGEOM_CAPSULE:
      return "capsule";
    case mjGEOM_ELLIPSOID:
      return "ellipsoid";
    case mjGEOM_CYLINDER:
      return "cylinder";
    case mjGEOM_BOX:
      return "box";
    case mjGEOM_MESH:
      return "mesh";
    default:
      return nullptr;  // height fields and others are not drawn
  }
}

// A body moves with the simulation when it or one of its ancestors is a mocap body or has a joint.
bool moves(const mjModel* m, int b) {
  for (; b > 0; b = m->body_parentid[b]) {
    if (m->body_mocapid[b] >= 0 || m->body_jntnum[b] > 0) return true;
  }
  return false;
}

bool file_exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

bool make_dirs(const std::string& d) {
  std::string path;
  for (std::size_t i = 0; i <= d.size(); ++i) {
    if ((i == d.size() || d[i] == '/') && !path.empty()) {
      if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) return false;
    }
    if (i < d.size()) path += d[i];
  }
  return true;
}

// printf's %.*g, or null for a non-finite value (JSON has no NaN).
std::string num(double v, int digits) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// The value as the log writes it and the viewer reads it back.
double logged(double v, int digits) { return std::strtod(num(v, digits).c_str(), nullptr); }

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      o += '\\';
      o += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      o += buf;
    } else {
      o += ch;
    }
  }
  return o + "\"";
}

template <typename T>
void array(std::ostream& o, const std::vector<T>& v, int digits) {
  o << '[';
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) o << ',';
    o << num(static_cast<double>(v[i]), digits);
  }
  o << ']';
}

void vec(std::ostream& o, const Vector3d& v, int digits) {
  o << '[' << num(v.x(), digits) << ',' << num(v.y(), digits) << ',' << num(v.z(), digits) << ']';
}

void rotation(std::ostream& o, const Matrix3d& r, int digits) {
  o << '[';
  for (int i = 0; i < 9; ++i)
    o << (i > 0 ? "," : "") << num(r(i / 3, i % 3), digits);
  o << ']';
}

// Base64 of raw bytes (the meshes' float32 vertices and int32 faces, little-endian as x86-64).
std::string base64(const void* data, std::size_t n) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* b = static_cast<const unsigned char*>(data);
  std::string o;
  o.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const unsigned v = (b[i] << 16) | (i + 1 < n ? b[i + 1] << 8 : 0) | (i + 2 < n ? b[i + 2] : 0);
    o += k[(v >> 18) & 63];
    o += k[(v >> 12) & 63];
    o += i + 1 < n ? k[(v >> 6) & 63] : '=';
    o += i + 2 < n ? k[v & 63] : '=';
  }
  return o;
}

void copy_file(const std::string& from, const std::string& to) {
  std::ifstream in(from, std::ios::binary);
  if (!in) throw std::runtime_error("replay: cannot read '" + from + "'");
  std::ofstream out(to, std::ios::binary);
  out << in.rdbuf();
  if (!out) throw std::runtime_error("replay: cannot write '" + to + "'");
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("replay: cannot write '" + path + "'");
}

// Joint positions and the base pose: 9 significant digits (1e-8 rad, 1e-8 m at a few metres).
constexpr int kPoseDigits = 9;

}  // namespace

ReplayRecorder::ReplayRecorder(std::shared_ptr<const robot::RobotModel> model,
                               const std::array<int, kNumStandardLimbs>& limb_frames,
                               const motion::ContactSequence& sequence, const mjModel* m,
                               const mjData* d, const robot::Configuration& q, double rate,
                               double dt)
    : log_(std::make_shared<ReplayLog>()) {
  if (!(dt > 0.0)) param::fail("ReplayRecorder", "dt", dt, "> 0", "s");
  param::positive("HumanoidSimOptions", "replay_rate", rate, "Hz");
  every_ = std::max(1, static_cast<int>(std::lround(1.0 / (rate * dt))));
  log_->rate = 1.0 / (every_ * dt);
  log_->robot = model->name();
  log_->model = model;
  log_->limb_frames = limb_frames;
  log_->sequence = sequence;
  robot::Kinematics kin(*model, false);
  kin.update(q);
  // The robot's MuJoCo bodies are those named after a frame of the model: the URDF's links.
  auto robot_body = [&](int b) {
    for (; b > 0; b = m->body_parentid[b]) {
      const char* name = mj_id2name(m, mjOBJ_BODY, b);
      const int f = name != nullptr ? model->find_frame(name) : -1;
      if (f >= 0) return model->frame(f).body;
    }
    return -1;
  };
  std::vector<int> mesh_index(static_cast<std::size_t>(m->nmesh), -1);
  for (int g = 0; g < m->ngeom; ++g) {
    const char* type = geom_type_name(m->geom_type[g]);
    const float* rgba =
        m->geom_matid[g] >= 0 ? m->mat_rgba + 4 * m->geom_matid[g] : m->geom_rgba + 4 * g;
    if (type == nullptr || m->geom_group[g] > 2 || rgba[3] <= 0.0f) continue;
    ReplayGeom geom;
    geom.type = type;
    for (int k = 0; k < 3; ++k)
      geom.size(k) = m->geom_size[3 * g + k];
    for (int k = 0; k < 4; ++k)
      geom.rgba[static_cast<std::size_t>(k)] = rgba[k];
    const robot::Pose world = mujoco_pose(d->geom_xpos + 3 * g, d->geom_xmat + 9 * g);
    const int b = m->geom_bodyid[g];
    geom.body = robot_body(b);
    if (geom.body >= 0) {
      geom.pose = kin.body_pose(geom.body).inverse() * world;
    } else if (moves(m, b)) {
      const auto it = std::find(scene_body_ids_.begin(), scene_body_ids_.end(), b);
      geom.scene_body = static_cast<int>(it - scene_body_ids_.begin());
      if (it == scene_body_ids_.end()) {
        scene_body_ids_.push_back(b);
        const char* name = mj_id2name(m, mjOBJ_BODY, b);
        log_->scene_bodies.emplace_back(name != nullptr ? name : "");
      }
      geom.pose = mujoco_pose(d->xpos + 3 * b, d->xmat + 9 * b).inverse() * world;
    } else {
      geom.pose = world;
    }
    if (m->geom_type[g] == mjGEOM_MESH) {
      const int id = m->geom_dataid[g];
      if (id < 0) continue;
      int& index = mesh_index[static_cast<std::size_t>(id)];
      if (index < 0) {
        ReplayMesh mesh;
        const int v0 = m->mesh_vertadr[id], nv = m->mesh_vertnum[id];
        const int f0 = m->mesh_faceadr[id], nf = m->mesh_facenum[id];
        mesh.vertices.assign(m->mesh_vert + 3 * v0, m->mesh_vert + 3 * (v0 + nv));
        mesh.faces.assign(m->mesh_face + 3 * f0, m->mesh_face + 3 * (f0 + nf));
        index = static_cast<int>(log_->meshes.size());
        log_->meshes.push_back(std::move(mesh));
      }
      geom.mesh = index;
    }
    log_->geoms.push_back(std::move(geom));
  }
}

void ReplayRecorder::cycle(const Cycle& c) {
  if (c.times.total >= worst_.total) worst_ = c.times;  // reset to zero at every frame
  worst_status_ = std::max(worst_status_, static_cast<int>(c.status));
  if (count_++ % every_ != 0) return;
  ReplayLog& l = *log_;
  auto push3 = [](std::vector<double>& v, const Vector3d& x) {
    v.insert(v.end(), x.data(), x.data() + 3);
  };
  l.t.push_back(c.t);
  push3(l.base_position, c.q->base_position);
  const Eigen::Quaterniond quat(c.q->base_rotation);
  l.base_quaternion.insert(l.base_quaternion.end(), {quat.w(), quat.x(), quat.y(), quat.z()});
  l.joints.insert(l.joints.end(), c.q->joints.data(), c.q->joints.data() + c.q->joints.size());
  push3(l.com_true, c.com_true);
  push3(l.com_desired, c.com_desired);
  push3(l.com_planned, c.com_planned);
  push3(l.com_ref, c.com_ref);
  push3(l.zmp_measured, c.zmp_measured);
  for (int i = 0; i < kNumStandardLimbs; ++i) {
    const auto li = static_cast<std::size_t>(i);
    const robot::Pose end = c.kin->frame_pose(l.limb_frames[li]);
    push3(l.limb_position, end.position);
    push3(l.force_measured, end.rotation * c.measured[li].head<3>());
    push3(l.force_desired, end.rotation * c.desired[li].head<3>());
    l.normal_measured.push_back(c.measured[li](2));
    l.normal_desired.push_back(c.desired[li](2));
  }
  l.contact_mask.push_back(c.contact_mask);
  l.status.push_back(worst_status_);
  l.tilt_deg.push_back(c.tilt_deg);
  l.update_total.push_back(worst_.total);
  l.update_validation.push_back(worst_.validation);
  l.update_estimation.push_back(worst_.estimation);
  l.update_controller.push_back(worst_.controller);
  l.update_ik.push_back(worst_.ik);
  for (const int b : scene_body_ids_) {
    l.scene_pose.insert(l.scene_pose.end(), c.d->xpos + 3 * b, c.d->xpos + 3 * b + 3);
    l.scene_pose.insert(l.scene_pose.end(), c.d->xquat + 4 * b, c.d->xquat + 4 * b + 4);
  }
  worst_ = WholeBodyStageTimes{};
  worst_status_ = 0;
}

std::string default_viewer_dir() {
  if (const char* env = std::getenv("MCPC_VIEWER_DIR")) return env;
  const std::string dirs = MCPC_VIEWER_DIRS;  // ':'-separated
  for (std::size_t begin = 0; begin <= dirs.size();) {
    const std::size_t end = std::min(dirs.find(':', begin), dirs.size());
    const std::string dir = dirs.substr(begin, end - begin);
    if (!dir.empty() && file_exists(dir + "/viewer.js")) return dir;
    begin = end + 1;
  }
  return "";
}

void write_replay(const ReplayLog& log, const std::string& dir, const std::string& motion_name,
                  const std::string& summary_json, const std::string& viewer_dir, int checks) {
  const std::size_t n = log.t.size();
  if (n == 0 || !log.model) throw std::invalid_argument("replay: the log is empty");
  if (viewer_dir.empty() || !file_exists(viewer_dir + "/viewer.js")) {
    throw std::runtime_error(
        "replay: the viewer is not built (viewer/ needs node and npm: docs/viewer.md); looked in "
        "'" +
        viewer_dir + "'");
  }
  if (!make_dirs(dir)) {
    throw std::runtime_error("replay: cannot create '" + dir + "': " + std::strerror(errno));
  }
  copy_file(viewer_dir + "/index.html", dir + "/index.html");
  copy_file(viewer_dir + "/viewer.js", dir + "/viewer.js");
  const robot::RobotModel& model = *log.model;

  std::ostringstream g;  // geometry.js
  g << "globalThis.MCPC_GEOMETRY = {\"geoms\":[";
  for (std::size_t i = 0; i < log.geoms.size(); ++i) {
    const ReplayGeom& x = log.geoms[i];
    const Eigen::Quaterniond q(x.pose.rotation);
    g << (i > 0 ? ",\n" : "\n") << "{\"type\":\"" << x.type << "\",\"body\":" << x.body
      << ",\"scene_body\":" << x.scene_body << ",\"size\":";
    vec(g, x.size, 9);
    g << ",\"p\":";
    vec(g, x.pose.position, 12);
    g << ",\"q\":[" << num(q.w(), 12) << ',' << num(q.x(), 12) << ',' << num(q.y(), 12) << ','
      << num(q.z(), 12) << "],\"rgba\":[" << num(x.rgba[0], 4) << ',' << num(x.rgba[1], 4) << ','
      << num(x.rgba[2], 4) << ',' << num(x.rgba[3], 4) << "],\"mesh\":" << x.mesh << '}';
  }
  g << "],\n\"meshes\":[";
  for (std::size_t i = 0; i < log.meshes.size(); ++i) {
    const ReplayMesh& mesh = log.meshes[i];
    g << (i > 0 ? ",\n" : "\n") << "{\"vertices\":\""
      << base64(mesh.vertices.data(), mesh.vertices.size() * sizeof(float)) << "\",\"faces\":\""
      << base64(mesh.faces.data(), mesh.faces.size() * sizeof(int)) << "\"}";
  }
  g << "]};\n";
  write_text(dir + "/geometry.js", g.str());

  std::ostringstream o;  // replay.js
  o << "globalThis.MCPC_REPLAY = {\"format\":1,\"motion\":" << json_string(motion_name)
    << ",\"robot\":" << json_string(log.robot) << ",\"rate\":" << num(log.rate, 9)
    << ",\n\"summary\":" << (summary_json.empty() ? "null" : summary_json) << ",\n\"limbs\":[";
  for (int l = 0; l < kNumStandardLimbs; ++l)
    o << (l > 0 ? "," : "") << '"' << limb_name(l) << '"';
  o << "],\n\"bodies\":[";
  for (int b = 0; b < model.num_bodies(); ++b) {
    const robot::Body& body = model.body(b);
    o << (b > 0 ? ",\n" : "\n") << "{\"name\":" << json_string(model.body_name(b))
      << ",\"parent\":" << body.parent << ",\"p\":";
    vec(o, body.placement.position, 17);
    o << ",\"R\":";
    rotation(o, body.placement.rotation, 17);
    o << ",\"axis\":";
    vec(o, body.axis, 17);
    o << ",\"joint\":\""
      << (b == 0                                      ? "base"
          : body.type == robot::JointType::kPrismatic ? "prismatic"
                                                      : "revolute")
      << "\"}";
  }
  o << "],\n\"joints\":[";
  for (int j = 0; j < model.num_joints(); ++j) {
    o << (j > 0 ? "," : "") << json_string(model.joint(j).name);
  }
  o << "],\n\"limb_frames\":[";
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const robot::Frame& f = model.frame(log.limb_frames[static_cast<std::size_t>(l)]);
    o << (l > 0 ? "," : "") << "{\"name\":" << json_string(f.name) << ",\"body\":" << f.body
      << ",\"p\":";
    vec(o, f.placement.position, 17);
    o << ",\"R\":";
    rotation(o, f.placement.rotation, 17);
    o << '}';
  }
  o << "],\n\"scene_bodies\":[";
  for (std::size_t i = 0; i < log.scene_bodies.size(); ++i) {
    o << (i > 0 ? "," : "") << json_string(log.scene_bodies[i]);
  }
  // The contact phases of C^d, each with its polygon (or grasp points) in the contact frame.
  o << "],\n\"contacts\":[";
  bool first = true;
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    for (const motion::LimbPhase& p : log.sequence.phases(l)) {
      if (p.kind != motion::PhaseKind::kContact) continue;
      const motion::ContactSpec& c = p.contact;
      o << (first ? "\n" : ",\n") << "{\"limb\":" << l << ",\"start\":" << num(p.start, 9)
        << ",\"end\":" << num(p.end, 9) << ",\"kind\":\""
        << (c.kind == motion::ContactKind::kGrasp ? "grasp" : "surface") << "\",\"p\":";
      first = false;
      vec(o, c.pose.position, 12);
      o << ",\"R\":";
      rotation(o, c.pose.rotation, 12);
      o << ",\"vertices\":[";
      for (int v = 0; v < c.num_vertices; ++v) {
        if (v > 0) o << ',';
        vec(o, c.vertex_frames[static_cast<std::size_t>(v)].position, 9);
      }
      o << "],\"motion\":{\"period\":" << num(c.motion.period, 9)
        << ",\"phase\":" << num(c.motion.phase, 9) << ",\"translation\":";
      vec(o, c.motion.translation_amplitude, 9);
      o << ",\"rotation\":";
      vec(o, c.motion.rotation_amplitude, 9);
      o << "}}";
    }
  }
  o << "],\n\"frames\":{\n";
  auto field = [&](const char* name, const auto& v, int digits, bool last = false) {
    o << '"' << name << "\":";
    array(o, v, digits);
    o << (last ? "\n" : ",\n");
  };
  field("t", log.t, 9);
  field("base_position", log.base_position, kPoseDigits);
  field("base_quaternion", log.base_quaternion, kPoseDigits);
  field("joints", log.joints, kPoseDigits);
  field("com_true", log.com_true, 7);
  field("com_desired", log.com_desired, 7);
  field("com_planned", log.com_planned, 7);
  field("com_ref", log.com_ref, 7);
  field("zmp_measured", log.zmp_measured, 6);
  field("limb_position", log.limb_position, 7);
  field("force_measured", log.force_measured, 6);
  field("force_desired", log.force_desired, 6);
  field("normal_measured", log.normal_measured, 6);
  field("normal_desired", log.normal_desired, 6);
  field("contact_mask", log.contact_mask, 6);
  field("status", log.status, 2);
  field("tilt_deg", log.tilt_deg, 6);
  field("update_total", log.update_total, 5);
  field("update_validation", log.update_validation, 4);
  field("update_estimation", log.update_estimation, 4);
  field("update_controller", log.update_controller, 4);
  field("update_ik", log.update_ik, 4);
  field("scene_pose", log.scene_pose, kPoseDigits, true);
  // Every body's world pose from mcpc's kinematics of the joints and the base pose as logged
  // (the numbers the viewer reads), at `checks` frames spread over the run.
  o << "},\n\"checks\":[";
  robot::Kinematics kin(model, false);
  robot::Configuration q(model.num_joints());
  const int nc = std::max(1, std::min(checks, static_cast<int>(n)));
  const std::size_t nj = static_cast<std::size_t>(model.num_joints());
  for (int k = 0; k < nc; ++k) {
    const std::size_t i =
        nc == 1
            ? 0
            : static_cast<std::size_t>(std::lround(static_cast<double>(k) * (n - 1) / (nc - 1)));
    for (int r = 0; r < 3; ++r)
      q.base_position(r) = logged(log.base_position[3 * i + r], kPoseDigits);
    const double* bq = &log.base_quaternion[4 * i];
    q.base_rotation = Eigen::Quaterniond(logged(bq[0], kPoseDigits), logged(bq[1], kPoseDigits),
                                         logged(bq[2], kPoseDigits), logged(bq[3], kPoseDigits))
                          .normalized()
                          .toRotationMatrix();
    for (std::size_t j = 0; j < nj; ++j) {
      q.joints(static_cast<Eigen::Index>(j)) = logged(log.joints[nj * i + j], kPoseDigits);
    }
    kin.update(q);
    o << (k > 0 ? ",\n" : "\n") << "{\"frame\":" << i << ",\"t\":" << num(log.t[i], 9)
      << ",\"bodies\":[";
    for (int b = 0; b < model.num_bodies(); ++b) {
      const robot::Pose& p = kin.body_pose(b);
      o << (b > 0 ? "," : "") << "{\"p\":";
      vec(o, p.position, 17);
      o << ",\"R\":";
      rotation(o, p.rotation, 17);
      o << '}';
    }
    o << "]}";
  }
  o << "]};\n";
  write_text(dir + "/replay.js", o.str());
}

}  // namespace mcpc::sim
