// MuJoCo models generated from a URDF and a robot description (mcpc/mujoco/robot_mjcf.hpp).
#include "mcpc/mujoco/robot_mjcf.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

namespace mcpc::sim {
namespace {

using robot::DescribedRobot;
using robot::DescriptionKey;
using robot::FrameSpec;
using robot::Pose;
using robot::RobotDescription;

// The shortest text that reads back as the same double (the model is exactly the URDF's).
std::string num(double v) {
  char buf[40];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof(buf), v == 0.0 ? 0.0 : v);
  return std::string(buf, r.ptr);
}
std::string vec(const Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
std::string quat(const Matrix3d& r) {
  Eigen::Quaterniond q(r);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}
std::string pose_attributes(const Pose& p) {
  return " pos=\"" + vec(p.position) + "\" quat=\"" + quat(p.rotation) + "\"";
}

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '&')
      o += "&amp;";
    else if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

Pose to_pose(const urdf::Pose& p) {
  Pose o;
  o.position = Vector3d(p.position.x, p.position.y, p.position.z);
  o.rotation = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return o;
}

bool file_exists(const std::string& p) { return static_cast<bool>(std::ifstream(p)); }

std::string lower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string extension(const std::string& p) {
  const std::size_t dot = p.find_last_of('.');
  const std::size_t slash = p.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  return lower(p.substr(dot + 1));
}

bool mujoco_reads(const std::string& path) {
  const std::string e = extension(path);
  return e == "stl" || e == "obj" || e == "msh";
}

// The <name> of a ROS package manifest (package.xml), "" when the file is not one.
std::string package_name(const std::string& manifest) {
  std::ifstream in(manifest);
  if (!in) return "";
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  const std::size_t open = s.find("<name>");
  const std::size_t close = open == std::string::npos ? open : s.find("</name>", open);
  if (close == std::string::npos) return "";
  std::string n = s.substr(open + 6, close - open - 6);
  const auto blank = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  while (!n.empty() && blank(n.back()))
    n.pop_back();
  std::size_t k = 0;
  while (k < n.size() && blank(n[k]))
    ++k;
  return n.substr(k);
}

// The folder of ROS package `package` without ROS: the URDF's folder or one of its parents whose
// package.xml names it (a package's urdf/ or its root), or a folder of that name with such a
// manifest in one of those or in a ROS_PACKAGE_PATH entry (a workspace's src/). "" when none.
std::string package_dir(const std::string& urdf_dir, const std::string& package) {
  std::vector<std::string> roots;
  std::string start = urdf_dir;
  if (char* real = ::realpath(urdf_dir.c_str(), nullptr)) {  // its parents even when relative
    start = real;
    std::free(real);
  }
  for (std::string d = start;;) {
    roots.push_back(d);
    const std::size_t slash = d.find_last_of('/');
    if (slash == std::string::npos || d.empty() || d == "/") break;
    d = slash == 0 ? "/" : d.substr(0, slash);
  }
  if (const char* env = std::getenv("ROS_PACKAGE_PATH")) {
    std::stringstream paths(env);
    for (std::string d; std::getline(paths, d, ':');) {
      if (!d.empty()) roots.push_back(d);
    }
  }
  for (const std::string& d : roots) {
    const std::string base = d == "/" ? "" : d;
    if (package_name(base + "/package.xml") == package) return d;
    if (package_name(base + "/" + package + "/package.xml") == package) return base + "/" + package;
  }
  return "";
}

// A mesh file of the URDF as a path MuJoCo can open ("" when there is none): relative names
// against the URDF's folder, file:// stripped, package://NAME/ resolved by package_dir(); a
// format MuJoCo 2.2 does not read (COLLADA .dae) is replaced by a readable file of the same stem
// beside it.
std::string mesh_path(const std::string& urdf_dir, const std::string& name, std::string& why) {
  std::string p = name;
  if (p.rfind("file://", 0) == 0) p = p.substr(7);
  if (p.rfind("package://", 0) == 0) {
    const std::size_t slash = p.find('/', 10);
    const std::string package = p.substr(10, slash == std::string::npos ? slash : slash - 10);
    const std::string dir = package_dir(urdf_dir, package);
    if (dir.empty() || slash == std::string::npos) {
      why = "'" + name + "': no package.xml naming '" + package +
            "' in the URDF's folder, its parents or ROS_PACKAGE_PATH";
      return "";
    }
    p = dir + p.substr(slash);
  }
  if (!p.empty() && p[0] != '/') p = urdf_dir + "/" + p;
  if (!mujoco_reads(p)) {
    const std::size_t dot = p.find_last_of('.');
    const std::string stem = dot == std::string::npos ? p : p.substr(0, dot);
    for (const char* e : {".stl", ".STL", ".obj", ".OBJ"}) {
      if (file_exists(stem + e)) return stem + e;
    }
    why = "'" + name + "': MuJoCo 2.2 reads STL, OBJ and MSH meshes, and no such file is beside it";
    return "";
  }
  if (!file_exists(p)) {
    why = "'" + name + "': no such file (" + p + ")";
    return "";
  }
  return p;
}

class Writer {
 public:
  explicit Writer(const DescribedRobot& r) : r_(r), d_(r.description()) {
    const std::size_t slash = d_.urdf.find_last_of('/');
    urdf_dir_ = slash == std::string::npos ? "." : d_.urdf.substr(0, slash);
  }

  RobotMjcf run() {
    model_ = urdf::parseURDFFile(d_.urdf);
    if (!model_) r_.fail(d_.urdf_at, "urdfdom cannot parse " + d_.urdf);
    check_sensors();
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const robot::LimbDescription& ld = d_.limbs[static_cast<std::size_t>(l)];
      if (!ld.present) continue;
      const std::size_t li = static_cast<std::size_t>(l);
      if (ld.ft.present) out_.ft_sites[li] = ld.ft.name;
      if (ld.grasp.present) {
        out_.grasp_sites[li] = ld.grasp.name;
        out_.grasp_bodies[li] = ld.end.link;
        if (!rigidly_attached(ld.grasp.link, ld.end.link)) {
          r_.fail(ld.grasp.at, "the grasp frame's link '" + ld.grasp.link +
                                   "' moves against the end frame's link '" + ld.end.link +
                                   "' (the simulated grip holds the body of the palm's box)");
        }
      }
      if (!ld.contact.empty()) out_.limb_geoms[li] = {std::string(limb_name(l)) + "_contact"};
    }
    out_.imu_site = d_.imu.name;
    if (!r_.has_servos()) {
      r_.fail(d_.servos_at.line > 0 ? d_.servos_at : DescriptionKey{0, "servos"},
              "missing: a generated MuJoCo model needs the servo groups");
    }
    // The floating base is the model's first body: the URDF's root, or its child below an
    // attachment root (a massless root link with one floating or fixed joint, which stays a
    // frame of the base: robot_model.hpp).
    std::ostringstream body;
    const robot::RobotModel& m = r_.model();
    base_ = model_->getLink(m.body_name(0));
    if (!base_) r_.fail(d_.urdf_at, "the model's base '" + m.body_name(0) + "' is not a URDF link");
    if (base_ != model_->getRoot()) {
      attachment_ = model_->getRoot()->name;
      attachment_in_base_ = m.frame(m.find_frame(attachment_)).placement;
    }
    write_body(base_, Pose{}, 2, body);
    std::ostringstream x;
    x << "<mujoco model=\"" << escape(d_.name) << "\">\n"
      << "  <!-- Generated by mcpc::sim::make_robot_mjcf from " << escape(d_.source) << " and "
      << escape(d_.urdf) << " -->\n"
      << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
      << "  <option timestep=\"" << num(d_.mujoco.timestep)
      << "\" gravity=\"0 0 -9.80665\" cone=\"elliptic\" integrator=\"Euler\"/>\n"
      << "  <default>\n"
      << "    <geom contype=\"0\" conaffinity=\"0\" rgba=\"0.7 0.7 0.75 1\"/>\n"
      << "    <default class=\"" << out_.contact_class << "\">\n"
      << "      <geom contype=\"1\" conaffinity=\"1\" condim=\"" << d_.contact.condim
      << "\" friction=\"" << num(d_.contact.friction[0]) << " " << num(d_.contact.friction[1])
      << " " << num(d_.contact.friction[2]) << "\" solref=\"" << num(d_.contact.solref[0]) << " "
      << num(d_.contact.solref[1]) << "\" solimp=\"" << num(d_.contact.solimp[0]) << " "
      << num(d_.contact.solimp[1]) << " " << num(d_.contact.solimp[2]) << "\" group=\""
      << (meshes_.empty() ? 0 : 3) << "\" rgba=\"0.3 0.3 0.8 1\"/>\n"
      << "    </default>\n"
      << "  </default>\n";
    if (!meshes_.empty()) {
      x << "  <asset>\n";
      for (std::size_t k = 0; k < meshes_.size(); ++k) {
        x << "    <mesh name=\"mcpc_mesh_" << k << "\" file=\"" << escape(meshes_[k].first)
          << "\" scale=\"" << vec(meshes_[k].second) << "\"/>\n";
      }
      x << "  </asset>\n";
    }
    x << "  <worldbody>\n" << body.str() << "  </worldbody>\n";
    x << "  <actuator>\n" << actuators_.str() << "  </actuator>\n";
    x << "  <sensor>\n" << sensors_.str() << "  </sensor>\n";
    x << "</mujoco>\n";
    out_.xml = x.str();
    return out_;
  }

 private:
  // The generated sensor measures what the body of the sensor's link (and its subtree) exerts
  // on its parent: the payload must be that subtree.
  void check_sensors() const {
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const robot::LimbDescription& ld = d_.limbs[static_cast<std::size_t>(l)];
      if (!ld.ft.present) continue;
      const urdf::LinkConstSharedPtr link = model_->getLink(ld.ft.link);
      if (!link || !link->getParent()) {
        r_.fail(ld.ft.at,
                "the sensor's link '" + ld.ft.link +
                    "' is the root: a simulated sensor cuts between a link and its parent");
      }
      std::vector<std::string> subtree;
      std::vector<urdf::LinkConstSharedPtr> stack = {link};
      while (!stack.empty()) {
        const urdf::LinkConstSharedPtr k = stack.back();
        stack.pop_back();
        if (k->inertial && k->inertial->mass > 0.0) subtree.push_back(k->name);
        for (const urdf::LinkSharedPtr& c : k->child_links)
          stack.push_back(c);
      }
      std::vector<std::string> payload = r_.payload(l);
      std::sort(payload.begin(), payload.end());
      std::sort(subtree.begin(), subtree.end());
      if (payload != subtree) {
        std::string list;
        for (const std::string& s : subtree)
          list += (list.empty() ? "" : ", ") + s;
        r_.fail(ld.payload_at, "the simulated sensor on '" + ld.ft.link +
                                   "' carries its subtree [" + list +
                                   "]: write 'subtree' (or list exactly these)");
      }
    }
  }

  bool rigidly_attached(const std::string& a, const std::string& b) const {
    const robot::RobotModel& m = r_.model();
    return m.frame(m.frame_index(a)).body == m.frame(m.frame_index(b)).body;
  }

  const robot::LockedJoint* locked(const std::string& joint) const {
    for (const robot::LockedJoint& j : d_.locked) {
      if (j.name == joint) return &j;
    }
    return nullptr;
  }

  void write_body(const urdf::LinkConstSharedPtr& link, const Pose& placement, int depth,
                  std::ostringstream& o) {
    const std::string in(static_cast<std::size_t>(2 * depth), ' ');
    const std::string in2 = in + "  ";
    o << in << "<body name=\"" << escape(link->name) << "\"" << pose_attributes(placement) << ">\n";
    const urdf::JointConstSharedPtr pj = link == base_ ? nullptr : link->parent_joint;
    if (!pj) {
      o << in2 << "<freejoint name=\"mcpc_root\"/>\n";
    } else if (pj->type != urdf::Joint::FIXED && locked(pj->name) == nullptr) {
      write_joint(*pj, in2, o);
    }
    if (link->inertial && link->inertial->mass > 0.0) {
      const urdf::Inertial& i = *link->inertial;
      const Pose p = to_pose(i.origin);
      Matrix3d local;
      local << i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz;
      const Matrix3d w = p.rotation * local * p.rotation.transpose();
      o << in2 << "<inertial pos=\"" << vec(p.position) << "\" mass=\"" << num(i.mass)
        << "\" fullinertia=\"" << num(w(0, 0)) << " " << num(w(1, 1)) << " " << num(w(2, 2)) << " "
        << num(w(0, 1)) << " " << num(w(0, 2)) << " " << num(w(1, 2)) << "\"/>\n";
    }
    write_visuals(*link, in2, o);
    write_frames(link->name, in2, o);
    if (link == base_ && !attachment_.empty()) {
      write_frames(attachment_, in2, o, attachment_in_base_);
    }
    for (const urdf::JointSharedPtr& cj : link->child_joints) {
      const urdf::LinkConstSharedPtr child = model_->getLink(cj->child_link_name);
      Pose p = to_pose(cj->parent_to_joint_origin_transform);
      if (const robot::LockedJoint* lk = locked(cj->name)) {
        const Vector3d axis = Vector3d(cj->axis.x, cj->axis.y, cj->axis.z).normalized();
        Pose motion;
        if (cj->type == urdf::Joint::PRISMATIC) {
          motion.position = lk->value * axis;
        } else {
          motion.rotation = Eigen::AngleAxisd(lk->value, axis).toRotationMatrix();
        }
        p = p * motion;
      }
      write_body(child, p, depth + 1, o);
    }
    o << in << "</body>\n";
  }

  void write_joint(const urdf::Joint& j, const std::string& in, std::ostringstream& o) {
    const robot::RobotModel& m = r_.model();
    const int jm = m.find_joint(j.name);
    const robot::Joint& joint = m.joint(jm);
    const DescribedRobot::Servo s = r_.servo(jm);
    const bool slide = j.type == urdf::Joint::PRISMATIC;
    const bool limited = std::isfinite(joint.lower) && std::isfinite(joint.upper);
    o << in << "<joint name=\"" << escape(j.name) << "\" type=\"" << (slide ? "slide" : "hinge")
      << "\" axis=\"" << vec(Vector3d(j.axis.x, j.axis.y, j.axis.z).normalized()) << "\"";
    if (limited)
      o << " limited=\"true\" range=\"" << num(joint.lower) << " " << num(joint.upper) << "\"";
    o << " armature=\"" << num(s.armature) << "\" damping=\"" << num(s.damping) << "\"/>\n";
    actuators_ << "    <general name=\"" << escape(j.name) << "\" joint=\"" << escape(j.name)
               << "\"";
    if (limited) {
      actuators_ << " ctrllimited=\"true\" ctrlrange=\"" << num(joint.lower) << " "
                 << num(joint.upper) << "\"";
    }
    if (std::isfinite(joint.effort)) {
      actuators_ << " forcelimited=\"true\" forcerange=\"" << num(-joint.effort) << " "
                 << num(joint.effort) << "\"";
    }
    actuators_ << " gainprm=\"" << num(s.kp) << "\" biastype=\"affine\" biasprm=\"0 " << num(-s.kp)
               << " " << num(-s.kd) << "\"/>\n";
  }

  void write_visuals(const urdf::Link& link, const std::string& in, std::ostringstream& o) {
    const std::string& mode = d_.mujoco.meshes;
    if (mode == "none") return;
    std::vector<std::pair<urdf::Pose, urdf::GeometrySharedPtr>> items;
    std::vector<std::pair<urdf::Pose, urdf::GeometrySharedPtr>> fallback;
    for (const urdf::CollisionSharedPtr& c : link.collision_array) {
      if (c && c->geometry) fallback.emplace_back(c->origin, c->geometry);
    }
    if (mode == "visual") {
      for (const urdf::VisualSharedPtr& v : link.visual_array) {
        if (v && v->geometry) items.emplace_back(v->origin, v->geometry);
      }
    }
    if (items.empty()) items = fallback;
    for (std::size_t k = 0; k < items.size(); ++k) {
      const Pose p = to_pose(items[k].first);
      const urdf::Geometry& g = *items[k].second;
      std::string geom;
      if (g.type == urdf::Geometry::MESH) {
        const auto& mesh = static_cast<const urdf::Mesh&>(g);
        std::string why;
        std::string path = mesh_path(urdf_dir_, mesh.filename, why);
        if (path.empty() && mode == "visual" && k < fallback.size() &&
            fallback[k].second->type == urdf::Geometry::MESH) {
          std::string why2;
          path = mesh_path(urdf_dir_, static_cast<const urdf::Mesh&>(*fallback[k].second).filename,
                           why2);
        }
        if (path.empty()) {
          out_.notes.push_back("link '" + link.name + "': mesh " + why + ": not drawn");
          continue;
        }
        meshes_.emplace_back(path, Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z));
        geom = "type=\"mesh\" mesh=\"mcpc_mesh_" + std::to_string(meshes_.size() - 1) + "\"";
      } else if (g.type == urdf::Geometry::BOX) {
        const auto& b = static_cast<const urdf::Box&>(g);
        geom = "type=\"box\" size=\"" + vec(0.5 * Vector3d(b.dim.x, b.dim.y, b.dim.z)) + "\"";
      } else if (g.type == urdf::Geometry::CYLINDER) {
        const auto& c = static_cast<const urdf::Cylinder&>(g);
        geom = "type=\"cylinder\" size=\"" + num(c.radius) + " " + num(0.5 * c.length) + "\"";
      } else if (g.type == urdf::Geometry::SPHERE) {
        geom = "type=\"sphere\" size=\"" + num(static_cast<const urdf::Sphere&>(g).radius) + "\"";
      } else {
        continue;
      }
      o << in << "<geom " << geom << pose_attributes(p) << " group=\"1\"/>\n";
    }
  }

  // The description's frames on `link`, written in the body that holds it at `offset` (the
  // attachment root's frames in the base body).
  void write_frames(const std::string& link, const std::string& in, std::ostringstream& o,
                    const Pose& offset = Pose{}) {
    auto site = [&](const FrameSpec& f) {
      if (!f.present || f.link != link || !written_.insert(f.name).second) return;
      o << in << "<site name=\"" << escape(f.name) << "\"" << pose_attributes(offset * f.pose)
        << " size=\"0.01\"/>\n";
    };
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const robot::LimbDescription& ld = d_.limbs[static_cast<std::size_t>(l)];
      if (!ld.present) continue;
      site(ld.end);
      site(ld.grasp);
      if (ld.ft.present && ld.ft.link == link) {
        site(ld.ft);
        sensors_ << "    <force name=\"" << escape(ld.ft.name) << "_force\" site=\""
                 << escape(ld.ft.name) << "\"/>\n"
                 << "    <torque name=\"" << escape(ld.ft.name) << "_torque\" site=\""
                 << escape(ld.ft.name) << "\"/>\n";
      }
      if (ld.end.link == link && !ld.contact.empty()) {
        double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
        for (const Eigen::Vector2d& v : ld.contact) {
          x0 = std::min(x0, v.x());
          x1 = std::max(x1, v.x());
          y0 = std::min(y0, v.y());
          y1 = std::max(y1, v.y());
        }
        const double t = d_.contact.thickness;
        const Vector3d centre =
            ld.end.pose.act(Vector3d(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * t));
        Pose box;
        box.position = centre;
        box.rotation = ld.end.pose.rotation;
        box = offset * box;
        o << in << "<geom name=\"" << limb_name(l) << "_contact\" class=\"" << out_.contact_class
          << "\" type=\"box\" size=\"" << vec(Vector3d(0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * t))
          << "\"" << pose_attributes(box) << "/>\n";
      }
    }
    if (d_.imu.link == link) {
      site(d_.imu);
      sensors_ << "    <framequat name=\"" << escape(d_.imu.name)
               << "_quat\" objtype=\"site\" objname=\"" << escape(d_.imu.name) << "\"/>\n"
               << "    <gyro name=\"" << escape(d_.imu.name) << "_gyro\" site=\""
               << escape(d_.imu.name) << "\"/>\n"
               << "    <accelerometer name=\"" << escape(d_.imu.name) << "_acc\" site=\""
               << escape(d_.imu.name) << "\"/>\n";
    }
  }

  const DescribedRobot& r_;
  const RobotDescription& d_;
  std::string urdf_dir_;
  urdf::ModelInterfaceSharedPtr model_;
  urdf::LinkConstSharedPtr base_;
  std::string attachment_;  // the attachment root's name, "" without one
  Pose attachment_in_base_;
  std::vector<std::pair<std::string, Vector3d>> meshes_;
  std::set<std::string> written_;
  std::ostringstream actuators_, sensors_;
  RobotMjcf out_;
};

}  // namespace

RobotMjcf make_robot_mjcf(const robot::DescribedRobot& robot) { return Writer(robot).run(); }

}  // namespace mcpc::sim
