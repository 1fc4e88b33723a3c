// Robot description files (format: docs/robots.md). Every error names the file, the 1-based line
// and the key path ("limbs.left_foot.ft.link"); unknown and repeated keys are errors too.
#include "mcpc/robot/robot_description.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

#include "mcpc/math/so3.hpp"
#include "mcpc/robot/kinematics.hpp"

namespace mcpc::robot {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr const char* kLimbKeys[kNumStandardLimbs] = {"left_foot", "right_foot", "left_hand",
                                                      "right_hand"};

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string folder_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string resolve_path(const std::string& base_dir, const std::string& p) {
  if (p.empty() || p[0] == '/') return p;
  return base_dir + "/" + p;
}

std::string number_text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

class Reader {
 public:
  Reader(std::string source, std::string base_dir)
      : source_(std::move(source)), base_dir_(std::move(base_dir)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key,
                         const std::string& msg) const {
    fail_line(at.IsDefined() ? at.Mark().line + 1 : 0, key, msg);
  }
  [[noreturn]] void fail_line(int line, const std::string& key, const std::string& msg) const {
    std::ostringstream os;
    os << source_ << ":" << std::max(0, line) << ": " << key << ": " << msg;
    throw RobotDescriptionError(os.str(), std::max(0, line), key);
  }
  DescriptionKey key_of(const YAML::Node& n, const std::string& key) const {
    return DescriptionKey{n.IsDefined() ? n.Mark().line + 1 : 0, key};
  }

  // Line of `key` itself in `map` (a block map's own mark is its first entry's line).
  static int key_line(const YAML::Node& map, const char* key) {
    for (auto it = map.begin(); it != map.end(); ++it) {
      if (it->first.Scalar() == key) return it->first.Mark().line + 1;
    }
    return map.IsDefined() ? map.Mark().line + 1 : 0;
  }

  void require_map(const YAML::Node& n, const std::string& key) const {
    if (!n.IsMap()) fail(n, key, "must be a map");
  }

  // Unknown keys are errors (a typo must not pass as a default), and so are repeated ones
  // (yaml-cpp keeps both and map[key] returns the first).
  void check_keys(const YAML::Node& map, const std::string& path,
                  std::initializer_list<const char*> allowed) const {
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (!seen.insert(k).second) fail(it->first, join(path, k), "duplicate key");
      bool found = false;
      for (const char* a : allowed)
        found = found || k == a;
      if (!found) {
        std::string list;
        for (const char* a : allowed)
          list += std::string(list.empty() ? "" : ", ") + a;
        fail(it->first, join(path, k), "unknown key (allowed: " + list + ")");
      }
    }
  }

  double to_double(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(n, key, "must be a number");
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, key, "must be a number, got '" + n.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(n, key, "must be finite");
    return v;
  }

  double number(const YAML::Node& map, const std::string& path, const char* key, double def,
                bool required = false) const {
    const YAML::Node n = map[key];
    if (!n) {
      if (required) fail(map, join(path, key), "missing (required)");
      return def;
    }
    return to_double(n, join(path, key));
  }

  double positive(const YAML::Node& map, const std::string& path, const char* key, double def,
                  bool required = false) const {
    const double v = number(map, path, key, def, required);
    if (!(v > 0.0))
      fail(map[key] ? map[key] : map, join(path, key), "must be > 0, got " + number_text(v));
    return v;
  }

  double non_negative(const YAML::Node& map, const std::string& path, const char* key,
                      double def) const {
    const double v = number(map, path, key, def);
    if (!(v >= 0.0)) fail(map[key], join(path, key), "must be >= 0, got " + number_text(v));
    return v;
  }

  std::string text(const YAML::Node& map, const std::string& path, const char* key,
                   const std::string& def, bool required = false) const {
    const YAML::Node n = map[key];
    if (!n) {
      if (required) fail(map, join(path, key), "missing (required)");
      return def;
    }
    if (!n.IsScalar() || n.Scalar().empty()) fail(n, join(path, key), "must be a non-empty string");
    return n.Scalar();
  }

  std::vector<double> numbers(const YAML::Node& n, const std::string& key,
                              std::size_t count) const {
    if (!n.IsSequence() || n.size() != count) {
      fail(n, key, "must be a list of " + std::to_string(count) + " numbers");
    }
    std::vector<double> v;
    for (std::size_t i = 0; i < count; ++i)
      v.push_back(to_double(n[i], key));
    return v;
  }

  // `count` numbers, each > 0 and finite.
  std::vector<double> positive_numbers(const YAML::Node& n, const std::string& key,
                                       std::size_t count) const {
    std::vector<double> v = numbers(n, key, count);
    for (double x : v) {
      if (!(x > 0.0) || !std::isfinite(x)) fail(n, key, "must be > 0 and finite");
    }
    return v;
  }

  std::vector<std::string> names(const YAML::Node& n, const std::string& key) const {
    std::vector<std::string> out;
    if (n.IsScalar() && !n.Scalar().empty()) {
      out.push_back(n.Scalar());
      return out;
    }
    if (!n.IsSequence() || n.size() == 0)
      fail(n, key, "must be a name or a non-empty list of names");
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!n[i].IsScalar() || n[i].Scalar().empty()) fail(n[i], key, "must be a name");
      out.push_back(n[i].Scalar());
    }
    return out;
  }

  // {link, position, rpy_deg | rpy, name}
  FrameSpec frame(const YAML::Node& n, const std::string& path, const std::string& default_name,
                  std::initializer_list<const char*> extra_keys = {}) const {
    require_map(n, path);
    std::vector<const char*> keys = {"link", "position", "rpy", "rpy_deg", "name"};
    keys.insert(keys.end(), extra_keys.begin(), extra_keys.end());
    check_keys_vec(n, path, keys);
    FrameSpec f;
    f.present = true;
    f.link = text(n, path, "link", "", true);
    f.at = key_of(n["link"], join(path, "link"));
    if (n["position"]) {
      const std::vector<double> p = numbers(n["position"], join(path, "position"), 3);
      f.pose.position = Vector3d(p[0], p[1], p[2]);
    }
    if (n["rpy_deg"] && n["rpy"])
      fail(n["rpy"], join(path, "rpy"), "give rpy or rpy_deg, not both");
    if (n["rpy_deg"] || n["rpy"]) {
      const bool deg = static_cast<bool>(n["rpy_deg"]);
      const char* k = deg ? "rpy_deg" : "rpy";
      const std::vector<double> r = numbers(n[k], join(path, k), 3);
      f.pose.rotation = so3::from_euler_zyx(Vector3d(r[0], r[1], r[2]) * (deg ? kDeg : 1.0));
    }
    const bool identity =
        f.pose.position.isZero(0.0) && (f.pose.rotation - Matrix3d::Identity()).isZero(0.0);
    f.name = text(n, path, "name", identity ? f.link : default_name);
    return f;
  }

  void check_keys_vec(const YAML::Node& map, const std::string& path,
                      const std::vector<const char*>& allowed) const {
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (!seen.insert(k).second) fail(it->first, join(path, k), "duplicate key");
      if (std::find_if(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; }) ==
          allowed.end()) {
        std::string list;
        for (const char* a : allowed)
          list += std::string(list.empty() ? "" : ", ") + a;
        fail(it->first, join(path, k), "unknown key (allowed: " + list + ")");
      }
    }
  }

  // Contact polygon: {size: [x, y], centre: [x, y]} or {polygon: [[x, y], ...]}.
  std::vector<Eigen::Vector2d> polygon(const YAML::Node& n, const std::string& path) const {
    require_map(n, path);
    check_keys(n, path, {"size", "centre", "polygon"});
    std::vector<Eigen::Vector2d> out;
    if (n["polygon"]) {
      if (n["size"] || n["centre"])
        fail(n["polygon"], path, "give polygon or size/centre, not both");
      const YAML::Node vs = n["polygon"];
      const std::string key = join(path, "polygon");
      if (!vs.IsSequence() || vs.size() < 3 || vs.size() > 8) {
        fail(vs, key, "must be a list of 3 to 8 [x, y] points");
      }
      for (std::size_t i = 0; i < vs.size(); ++i) {
        const std::vector<double> p = numbers(vs[i], key, 2);
        out.emplace_back(p[0], p[1]);
      }
      // Convex and counter-clockwise seen from +z (the contact normal).
      for (std::size_t i = 0; i < out.size(); ++i) {
        const Eigen::Vector2d a = out[(i + 1) % out.size()] - out[i];
        const Eigen::Vector2d b = out[(i + 2) % out.size()] - out[(i + 1) % out.size()];
        if (a.x() * b.y() - a.y() * b.x() <= 0.0) {
          fail(vs, key, "must be convex and counter-clockwise seen from the contact normal (+z)");
        }
      }
      return out;
    }
    if (!n["size"]) fail(n, join(path, "size"), "missing (give size or polygon)");
    const std::vector<double> s = numbers(n["size"], join(path, "size"), 2);
    if (!(s[0] > 0.0 && s[1] > 0.0)) fail(n["size"], join(path, "size"), "must be > 0");
    std::vector<double> c = {0.0, 0.0};
    if (n["centre"]) c = numbers(n["centre"], join(path, "centre"), 2);
    const double hx = 0.5 * s[0], hy = 0.5 * s[1];
    out = {{c[0] - hx, c[1] - hy},
           {c[0] + hx, c[1] - hy},
           {c[0] + hx, c[1] + hy},
           {c[0] - hx, c[1] + hy}};
    return out;
  }

  void limb(const YAML::Node& n, int l, int line, RobotDescription& d) const {
    const std::string path = join("limbs", kLimbKeys[l]);
    const std::string prefix = kLimbKeys[l];
    require_map(n, path);
    const bool hand = is_hand(l);
    if (hand) {
      check_keys(n, path, {"end", "contact", "ft", "grasp", "free_rotation"});
    } else {
      check_keys(n, path, {"end", "contact", "ft"});
    }
    LimbDescription& ld = d.limbs[static_cast<std::size_t>(l)];
    ld.present = true;
    if (!n["end"])
      fail_line(line, join(path, "end"), "missing (required: the limb's contact frame)");
    ld.end = frame(n["end"], join(path, "end"), prefix + "_end");
    if (n["contact"]) {
      ld.contact = polygon(n["contact"], join(path, "contact"));
      ld.contact_at = key_of(n["contact"], join(path, "contact"));
    }
    if (const YAML::Node f = n["ft"]) {
      const std::string fp = join(path, "ft");
      ld.ft = frame(f, fp, prefix + "_ft", {"payload"});
      const YAML::Node p = f["payload"];
      if (!p) fail(f, join(fp, "payload"), "missing (the links below the sensor, or 'subtree')");
      ld.payload_at = key_of(p, join(fp, "payload"));
      if (p.IsScalar() && p.Scalar() == "subtree") {
        ld.payload_subtree = true;
      } else {
        ld.payload = names(p, join(fp, "payload"));
      }
    }
    if (const YAML::Node g = n["grasp"]) {
      const std::string gp = join(path, "grasp");
      ld.grasp = frame(g, gp, prefix + "_grasp", {"width"});
      ld.grasp_width = positive(g, gp, "width", ld.grasp_width);
    }
    if (const YAML::Node f = n["free_rotation"]) {
      try {
        ld.free_rotation = f.as<bool>();
      } catch (const YAML::Exception&) {
        fail(f, join(path, "free_rotation"), "must be true or false");
      }
    }
  }

  std::vector<std::pair<std::string, double>> joint_values(const YAML::Node& n,
                                                           const std::string& path,
                                                           std::vector<DescriptionKey>& at) const {
    require_map(n, path);
    std::vector<std::pair<std::string, double>> out;
    std::set<std::string> seen;
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      const std::string key = join(path, k);
      if (!seen.insert(k).second) fail(it->first, key, "duplicate key");
      out.emplace_back(k, to_double(it->second, key));
      at.push_back(key_of(it->first, key));
    }
    return out;
  }

  void posture(const YAML::Node& n, RobotDescription& d) const {
    require_map(n, "posture");
    check_keys(n, "posture", {"joints", "crouch"});
    if (n["joints"]) d.posture = joint_values(n["joints"], "posture.joints", d.posture_at);
    if (const YAML::Node c = n["crouch"]) {
      require_map(c, "posture.crouch");
      check_keys(c, "posture.crouch", {"com_height", "direction"});
      if (!c["com_height"])
        fail_line(key_line(n, "crouch"), "posture.crouch.com_height", "missing (required)");
      if (!c["direction"])
        fail_line(key_line(n, "crouch"), "posture.crouch.direction", "missing (joint: rate)");
      d.crouch_com_height = positive(c, "posture.crouch", "com_height", 0.0, true);
      d.crouch_height_at = key_of(c["com_height"], "posture.crouch.com_height");
      if (!c["direction"]) fail(c, "posture.crouch.direction", "missing (joint: rate)");
      d.crouch_direction = joint_values(c["direction"], "posture.crouch.direction", d.crouch_at);
      if (d.crouch_direction.empty()) fail(c["direction"], "posture.crouch.direction", "is empty");
    }
  }

  void servos(const YAML::Node& n, int line, RobotDescription& d) const {
    d.servos_at = DescriptionKey{line, "servos"};
    if (!n.IsSequence() || n.size() == 0) fail(n, "servos", "must be a non-empty list of groups");
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string path = "servos[" + std::to_string(i) + "]";
      const YAML::Node g = n[i];
      require_map(g, path);
      check_keys(g, path, {"joints", "like", "kp", "kd", "armature", "damping"});
      ServoGroup s;
      s.at = key_of(g, path);
      if (!g["joints"]) fail(g, join(path, "joints"), "missing (required)");
      s.joints = names(g["joints"], join(path, "joints"));
      s.like = text(g, path, "like", "");
      if (!s.like.empty()) {
        bool known = false;
        for (const ServoClass& c : kServoClasses)
          known = known || s.like == c.name;
        if (!known)
          fail(g["like"], join(path, "like"),
               "must be leg, waist, arm or wrist, got '" + s.like + "'");
      }
      const bool needs = s.like.empty();
      s.kp = g["kp"] || needs ? positive(g, path, "kp", -1.0, needs) : -1.0;
      s.kd = g["kd"] || needs ? non_negative(g, path, "kd", needs ? 0.0 : -1.0) : -1.0;
      if (needs && !g["kd"]) fail(g, join(path, "kd"), "missing (required without 'like')");
      s.armature = g["armature"] ? non_negative(g, path, "armature", 0.0) : (needs ? 0.0 : -1.0);
      s.damping = g["damping"] ? non_negative(g, path, "damping", 0.0) : (needs ? 0.0 : -1.0);
      d.servos.push_back(s);
    }
  }

  template <std::size_t N>
  std::array<double, N> array(const YAML::Node& map, const std::string& path, const char* key,
                              const std::array<double, N>& def) const {
    if (!map[key]) return def;
    const std::vector<double> v = numbers(map[key], join(path, key), N);
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      if (!(v[i] >= 0.0)) fail(map[key], join(path, key), "must be >= 0");
      out[i] = v[i];
    }
    return out;
  }

  void contact(const YAML::Node& n, RobotDescription& d) const {
    require_map(n, "contact");
    check_keys(n, "contact", {"friction", "solref", "solimp", "condim", "thickness"});
    ContactDescription& c = d.contact;
    c.friction = array<3>(n, "contact", "friction", c.friction);
    if (!(c.friction[0] > 0.0))
      fail(n["friction"], "contact.friction", "sliding friction must be > 0");
    c.solref = array<2>(n, "contact", "solref", c.solref);
    if (!(c.solref[0] > 0.0 && c.solref[1] > 0.0))
      fail(n["solref"], "contact.solref", "must be > 0");
    c.solimp = array<3>(n, "contact", "solimp", c.solimp);
    if (!(c.solimp[0] < 1.0 && c.solimp[1] < 1.0 && c.solimp[0] <= c.solimp[1])) {
      fail(n["solimp"], "contact.solimp", "needs 0 <= dmin <= dmax < 1");
    }
    const double condim = number(n, "contact", "condim", c.condim);
    if (condim != 1.0 && condim != 3.0 && condim != 4.0 && condim != 6.0) {
      fail(n["condim"], "contact.condim", "must be 1, 3, 4 or 6");
    }
    c.condim = static_cast<int>(condim);
    c.thickness = positive(n, "contact", "thickness", c.thickness);
  }

  template <class T, class Get>
  void per_limb(const YAML::Node& n, const std::string& path, std::array<T, kNumStandardLimbs>& out,
                Get get) const {
    require_map(n, path);
    check_keys(n, path, {"left_foot", "right_foot", "left_hand", "right_hand"});
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      if (n[kLimbKeys[l]])
        out[static_cast<std::size_t>(l)] = get(n[kLimbKeys[l]], join(path, kLimbKeys[l]));
    }
  }

  void mujoco(const YAML::Node& n, RobotDescription& d) const {
    require_map(n, "mujoco");
    check_keys(n, "mujoco",
               {"model", "timestep", "meshes", "limb_geoms", "grasp_bodies", "contact_class",
                "ft_sites", "grasp_sites", "imu_site"});
    MujocoDescription& m = d.mujoco;
    m.at = key_of(n, "mujoco");
    if (n["model"]) m.model = resolve_path(base_dir_, text(n, "mujoco", "model", ""));
    m.timestep = positive(n, "mujoco", "timestep", m.timestep);
    m.meshes = text(n, "mujoco", "meshes", m.meshes);
    if (m.meshes != "visual" && m.meshes != "collision" && m.meshes != "none") {
      fail(n["meshes"], "mujoco.meshes", "must be visual, collision or none");
    }
    const bool own = !m.model.empty();
    for (const char* k :
         {"limb_geoms", "grasp_bodies", "contact_class", "ft_sites", "grasp_sites", "imu_site"}) {
      if (n[k] && !own) {
        fail(n[k], join("mujoco", k),
             "only with mujoco.model (a generated model names its geoms, bodies and sites itself)");
      }
    }
    auto one = [&](const YAML::Node& v, const std::string& key) {
      if (!v.IsScalar() || v.Scalar().empty()) fail(v, key, "must be a name");
      return v.Scalar();
    };
    if (n["limb_geoms"]) {
      per_limb(n["limb_geoms"], "mujoco.limb_geoms", m.limb_geoms,
               [&](const YAML::Node& v, const std::string& key) { return names(v, key); });
    }
    if (n["grasp_bodies"]) per_limb(n["grasp_bodies"], "mujoco.grasp_bodies", m.grasp_bodies, one);
    if (n["ft_sites"]) per_limb(n["ft_sites"], "mujoco.ft_sites", m.ft_sites, one);
    if (n["grasp_sites"]) per_limb(n["grasp_sites"], "mujoco.grasp_sites", m.grasp_sites, one);
    m.contact_class = text(n, "mujoco", "contact_class", "");
    m.imu_site = text(n, "mujoco", "imu_site", "");
  }

  void motion_fit(const YAML::Node& n, RobotDescription& d) const {
    require_map(n, "motion_fit");
    check_keys(n, "motion_fit",
               {"com_height", "foot_spacing", "hand_height_offset", "hand_lateral_offset",
                "hand_forward_offset", "grasp_height_offset", "grasp_lateral_offset",
                "grasp_forward_offset"});
    MotionFitDescription& f = d.motion_fit;
    f.at = key_of(n, "motion_fit");
    if (n["com_height"]) f.com_height = positive(n, "motion_fit", "com_height", 0.0);
    if (n["foot_spacing"]) f.foot_spacing = positive(n, "motion_fit", "foot_spacing", 0.0);
    if (n["hand_height_offset"]) {
      f.hand_height_offset = number(n, "motion_fit", "hand_height_offset", 0.0);
    }
    f.hand_lateral_offset = number(n, "motion_fit", "hand_lateral_offset", 0.0);
    f.hand_forward_offset = number(n, "motion_fit", "hand_forward_offset", 0.0);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (n["grasp_height_offset"]) {
      f.grasp_height_offset = number(n, "motion_fit", "grasp_height_offset", nan);
    }
    if (n["grasp_lateral_offset"]) {
      f.grasp_lateral_offset = number(n, "motion_fit", "grasp_lateral_offset", nan);
    }
    if (n["grasp_forward_offset"]) {
      f.grasp_forward_offset = number(n, "motion_fit", "grasp_forward_offset", nan);
    }
  }

  RobotDescription document(const YAML::Node& root) const {
    RobotDescription d;
    d.source = source_;
    if (!root.IsMap()) fail(root, "(top level)", "must be a map");
    check_keys(root, "",
               {"name", "urdf", "limbs", "imu", "posture", "lock", "servos", "contact", "mujoco",
                "motion_fit", "planner", "damping"});
    d.name = text(root, "", "name", "", true);
    d.urdf = resolve_path(base_dir_, text(root, "", "urdf", "", true));
    d.urdf_at = key_of(root["urdf"], "urdf");
    const YAML::Node limbs = root["limbs"];
    if (!limbs) fail(root, "limbs", "missing (required)");
    require_map(limbs, "limbs");
    check_keys(limbs, "limbs", {"left_foot", "right_foot", "left_hand", "right_hand"});
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      if (limbs[kLimbKeys[l]]) limb(limbs[kLimbKeys[l]], l, key_line(limbs, kLimbKeys[l]), d);
    }
    for (int l = 0; l < 2; ++l) {
      if (!d.limbs[static_cast<std::size_t>(l)].present) {
        fail(limbs, join("limbs", kLimbKeys[l]), "missing (both feet are required)");
      }
    }
    if (!root["imu"]) fail(root, "imu", "missing (required: the IMU's link and pose)");
    d.imu = frame(root["imu"], "imu", "imu");
    if (root["posture"]) posture(root["posture"], d);
    if (const YAML::Node lk = root["lock"]) {
      for (const auto& [name, value] : joint_values(lk, "lock", d.locked_at)) {
        d.locked.push_back(LockedJoint{name, value});
      }
    }
    if (root["servos"]) servos(root["servos"], key_line(root, "servos"), d);
    if (root["contact"]) contact(root["contact"], d);
    if (root["mujoco"]) mujoco(root["mujoco"], d);
    if (root["motion_fit"]) motion_fit(root["motion_fit"], d);
    if (const YAML::Node p = root["planner"]) {
      require_map(p, "planner");
      check_keys(p, "planner", {"inertia"});
      if (p["inertia"]) {
        const std::vector<double> v = positive_numbers(p["inertia"], "planner.inertia", 3);
        d.planner_inertia = Vector3d(v[0], v[1], v[2]);
        d.planner_inertia_at = key_of(p["inertia"], "planner.inertia");
      }
    }
    if (const YAML::Node dm = root["damping"]) {
      require_map(dm, "damping");
      check_keys(dm, "damping", {"foot_contact_kd"});
      if (dm["foot_contact_kd"]) {
        const std::vector<double> v =
            positive_numbers(dm["foot_contact_kd"], "damping.foot_contact_kd", 6);
        for (int i = 0; i < 6; ++i)
          d.foot_contact_kd(i) = v[static_cast<std::size_t>(i)];
        d.foot_contact_kd_at = key_of(dm["foot_contact_kd"], "damping.foot_contact_kd");
      }
    }
    // Frame names must be unique (they become model frames).
    std::vector<const FrameSpec*> frames = {&d.imu};
    for (const LimbDescription& ld : d.limbs) {
      for (const FrameSpec* f : {&ld.end, &ld.ft, &ld.grasp}) {
        if (f->present) frames.push_back(f);
      }
    }
    for (std::size_t i = 0; i < frames.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (frames[i]->name == frames[j]->name &&
            (frames[i]->link != frames[j]->link ||
             (frames[i]->pose.position - frames[j]->pose.position).norm() > 0.0 ||
             (frames[i]->pose.rotation - frames[j]->pose.rotation).norm() > 0.0)) {
          fail_line(frames[i]->at.line, frames[i]->at.key,
                    "frame name '" + frames[i]->name + "' is also used by " + frames[j]->at.key +
                        " for another pose (give one of them a 'name')");
        }
      }
    }
    return d;
  }

  RobotDescription parse(const std::string& yaml) const {
    YAML::Node root;
    try {
      root = YAML::Load(yaml);
    } catch (const YAML::Exception& e) {
      fail_line(e.mark.line + 1, "(syntax)", e.msg);
    }
    try {
      return document(root);
    } catch (const YAML::Exception& e) {
      fail_line(e.mark.line + 1, "(yaml)", e.msg);
    }
  }

 private:
  std::string source_;
  std::string base_dir_;
};

}  // namespace

std::string limb_key(int limb, const char* field) {
  return std::string("limbs.") + limb_name(limb) + "." + field;
}

bool glob_match(const std::string& pattern, const std::string& name) noexcept {
  // Iterative wildcard match with backtracking to the last '*'.
  std::size_t p = 0, n = 0, star = std::string::npos, mark = 0;
  while (n < name.size()) {
    if (p < pattern.size() && pattern[p] != '*' && pattern[p] == name[n]) {
      ++p;
      ++n;
    } else if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      mark = n;
    } else if (star != std::string::npos) {
      p = star + 1;
      n = ++mark;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*')
    ++p;
  return p == pattern.size();
}

RobotDescription load_robot_description_string(const std::string& yaml, const std::string& source,
                                               const std::string& base_dir) {
  if (yaml.size() > kMaxRobotDescriptionBytes) {
    throw RobotDescriptionError(
        source + ":0: (file): larger than " + std::to_string(kMaxRobotDescriptionBytes) + " bytes",
        0, "(file)");
  }
  return Reader(source, base_dir).parse(yaml);
}

RobotDescription load_robot_description(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RobotDescriptionError(path + ":0: (file): cannot be read", 0, "(file)");
  std::string s;
  char chunk[1 << 16];
  while (s.size() <= kMaxRobotDescriptionBytes && in.read(chunk, sizeof(chunk)).gcount() > 0) {
    s.append(chunk, static_cast<std::size_t>(in.gcount()));
  }
  return load_robot_description_string(s, path, folder_of(path));
}

// ---- DescribedRobot -------------------------------------------------------------------------

void DescribedRobot::fail(const DescriptionKey& at, const std::string& message) const {
  std::ostringstream os;
  os << d_.source << ":" << at.line << ": " << at.key << ": " << message;
  throw RobotDescriptionError(os.str(), at.line, at.key);
}

DescribedRobot DescribedRobot::from_file(const std::string& path) {
  return DescribedRobot(load_robot_description(path));
}

DescribedRobot::DescribedRobot(RobotDescription description) : d_(std::move(description)) {
  // The URDF as it is first: every name of the description is checked against it, so an error
  // names the description's key rather than the loader's option.
  // Only its names are read: its masses are checked with the locks applied (below), which may
  // join a massless dummy link to a body with mass.
  RobotModel plain = [&] {
    try {
      LoadOptions names_only;
      names_only.min_body_mass = 0.0;
      return RobotModel::from_urdf_file(d_.urdf, names_only);
    } catch (const std::invalid_argument& e) {
      fail(d_.urdf_at, e.what());
    }
  }();
  auto check_link = [&](const FrameSpec& f) {
    if (!f.present) return;
    if (plain.find_frame(f.link) < 0) fail(f.at, "'" + f.link + "' is not a link of " + d_.urdf);
  };
  check_link(d_.imu);
  for (const LimbDescription& l : d_.limbs) {
    check_link(l.end);
    check_link(l.ft);
    check_link(l.grasp);
  }
  auto check_joint = [&](const std::string& name, const DescriptionKey& at) {
    if (plain.find_joint(name) < 0) {
      fail(at, "'" + name + "' is not a movable joint of " + d_.urdf);
    }
  };
  for (std::size_t k = 0; k < d_.locked.size(); ++k)
    check_joint(d_.locked[k].name, d_.locked_at[k]);
  auto is_locked = [&](const std::string& name) {
    return std::any_of(d_.locked.begin(), d_.locked.end(),
                       [&](const LockedJoint& j) { return j.name == name; });
  };
  for (std::size_t k = 0; k < d_.posture.size(); ++k) {
    check_joint(d_.posture[k].first, d_.posture_at[k]);
    if (is_locked(d_.posture[k].first)) {
      fail(d_.posture_at[k], "'" + d_.posture[k].first + "' is locked (see 'lock')");
    }
  }
  for (std::size_t k = 0; k < d_.crouch_direction.size(); ++k) {
    check_joint(d_.crouch_direction[k].first, d_.crouch_at[k]);
    if (is_locked(d_.crouch_direction[k].first)) {
      fail(d_.crouch_at[k], "'" + d_.crouch_direction[k].first + "' is locked (see 'lock')");
    }
  }

  LoadOptions lo;
  lo.locked_joints = d_.locked;
  std::vector<const FrameSpec*> specs = {&d_.imu};
  for (const LimbDescription& l : d_.limbs) {
    for (const FrameSpec* f : {&l.end, &l.ft, &l.grasp}) {
      if (f->present) specs.push_back(f);
    }
  }
  for (const FrameSpec* f : specs) {
    if (f->name == f->link) continue;
    if (plain.find_frame(f->name) >= 0) {
      fail(f->at,
           "frame name '" + f->name + "' is a link of the URDF already (give another 'name')");
    }
    bool added = false;
    for (const ExtraFrame& e : lo.extra_frames)
      added = added || e.name == f->name;
    if (!added) lo.extra_frames.push_back(ExtraFrame{f->name, f->link, f->pose});
  }
  for (const LimbDescription& l : d_.limbs) {
    if (l.ft.present) lo.force_torque_frames.push_back(l.ft.name);
  }
  lo.imu_frames = {d_.imu.name};
  try {
    model_ = std::make_shared<const RobotModel>(RobotModel::from_urdf_file(d_.urdf, lo));
  } catch (const std::invalid_argument& e) {
    fail(d_.locked_at.empty() ? d_.urdf_at : d_.locked_at.front(), e.what());
  }
  resolve_payloads();
  compute_posture();
  resolve_servos();
}

const std::string& DescribedRobot::end_frame(int l) const {
  return d_.limbs.at(static_cast<std::size_t>(l)).end.name;
}
const std::string& DescribedRobot::ft_frame(int l) const {
  static const std::string kNone;
  const LimbDescription& ld = d_.limbs.at(static_cast<std::size_t>(l));
  return ld.ft.present ? ld.ft.name : kNone;
}
const std::string& DescribedRobot::grasp_frame(int l) const {
  static const std::string kNone;
  const LimbDescription& ld = d_.limbs.at(static_cast<std::size_t>(l));
  return ld.grasp.present ? ld.grasp.name : kNone;
}
const std::vector<std::string>& DescribedRobot::payload(int l) const {
  return payload_.at(static_cast<std::size_t>(l));
}
double DescribedRobot::payload_mass(int l) const {
  return payload_mass_.at(static_cast<std::size_t>(l));
}

void DescribedRobot::resolve_payloads() {
  const RobotModel& m = *model_;
  auto in_subtree = [&](int f, int root) {
    for (int k = f; k >= 0; k = m.frame(k).parent) {
      if (k == root) return true;
    }
    return false;
  };
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const std::size_t li = static_cast<std::size_t>(l);
    const LimbDescription& ld = d_.limbs[li];
    payload_[li].clear();
    payload_mass_[li] = 0.0;
    if (!ld.ft.present) continue;
    const int root = m.find_frame(ld.ft.link);
    if (ld.payload_subtree) {
      for (int f = 0; f < m.num_frames(); ++f) {
        const Frame& fr = m.frame(f);
        if (fr.has_inertial && fr.mass > 0.0 && in_subtree(f, root))
          payload_[li].push_back(fr.name);
      }
    } else {
      for (const std::string& name : ld.payload) {
        const int f = m.find_frame(name);
        if (f < 0) fail(ld.payload_at, "'" + name + "' is not a link of " + d_.urdf);
        const Frame& fr = m.frame(f);
        if (!fr.has_inertial || !(fr.mass > 0.0)) {
          fail(ld.payload_at, "link '" + name +
                                  "' has no mass: the payload is the weight the controller "
                                  "removes from the sensor's reading; list links with mass, or "
                                  "write 'subtree'");
        }
        if (!in_subtree(f, root)) {
          fail(ld.payload_at, "link '" + name + "' is not below the sensor's link '" + ld.ft.link +
                                  "' (the payload hangs below the sensor)");
        }
        if (std::find(payload_[li].begin(), payload_[li].end(), name) != payload_[li].end()) {
          fail(ld.payload_at, "link '" + name + "' is listed twice");
        }
        payload_[li].push_back(name);
      }
    }
    for (const std::string& name : payload_[li])
      payload_mass_[li] += m.frame(m.find_frame(name)).mass;
  }
}

void DescribedRobot::compute_posture() {
  const RobotModel& m = *model_;
  Eigen::VectorXd q = m.neutral_joints();
  for (std::size_t k = 0; k < d_.posture.size(); ++k) {
    const int j = m.find_joint(d_.posture[k].first);
    const Joint& jt = m.joint(j);
    const double v = d_.posture[k].second;
    if (v < jt.lower || v > jt.upper) {
      fail(d_.posture_at[k], number_text(v) + " is outside the joint's limits [" +
                                 number_text(jt.lower) + ", " + number_text(jt.upper) + "]");
    }
    q(j) = v;
  }
  Kinematics kin(m, false);
  const int lf = m.find_frame(d_.limbs[0].end.name), rf = m.find_frame(d_.limbs[1].end.name);
  Configuration c(m.num_joints());
  auto height = [&](const Eigen::VectorXd& joints) {
    c.joints = joints;
    kin.update(c);
    return kin.com().z() -
           0.5 * (kin.frame_pose(lf).position.z() + kin.frame_pose(rf).position.z());
  };
  if (std::isfinite(d_.crouch_com_height)) {
    Eigen::VectorXd dir = Eigen::VectorXd::Zero(m.num_joints());
    for (std::size_t k = 0; k < d_.crouch_direction.size(); ++k) {
      dir(m.find_joint(d_.crouch_direction[k].first)) = d_.crouch_direction[k].second;
    }
    // The largest s with q + s dir inside the limits.
    double s_max = std::numeric_limits<double>::infinity();
    for (int j = 0; j < m.num_joints(); ++j) {
      if (dir(j) > 0.0) s_max = std::min(s_max, (m.joint(j).upper - q(j)) / dir(j));
      if (dir(j) < 0.0) s_max = std::min(s_max, (m.joint(j).lower - q(j)) / dir(j));
    }
    if (!(s_max > 0.0) || !std::isfinite(s_max)) {
      fail(d_.crouch_at.front(),
           "the direction leaves the joint limits at once (a joint of it "
           "sits on its limit in the posture)");
    }
    const double target = d_.crouch_com_height;
    const double h0 = height(q), h1 = height(q + s_max * dir);
    if ((h0 - target) * (h1 - target) > 0.0) {
      fail(d_.crouch_height_at, number_text(target) +
                                    " m is not reached along the direction: the CoM is " +
                                    number_text(h0) + " m above the soles before the crouch and " +
                                    number_text(h1) + " m where a joint of it reaches its limit");
    }
    double lo = 0.0, hi = s_max;
    for (int it = 0; it < 100 && hi - lo > 1e-13; ++it) {
      const double mid = 0.5 * (lo + hi);
      ((height(q + mid * dir) - target) * (h0 - target) > 0.0 ? lo : hi) = mid;
    }
    q += 0.5 * (lo + hi) * dir;
  }
  posture_ = q;
  com_height_ = height(q);
  com_ = kin.com();
  inertia_ = kin.composite_inertia_com();
}

void DescribedRobot::resolve_servos() {
  const RobotModel& m = *model_;
  servo_.clear();
  if (d_.servos.empty()) return;
  std::vector<int> group(static_cast<std::size_t>(m.num_joints()), -1);
  for (std::size_t g = 0; g < d_.servos.size(); ++g) {
    const ServoGroup& sg = d_.servos[g];
    for (const std::string& pattern : sg.joints) {
      int matched = 0;
      for (int j = 0; j < m.num_joints(); ++j) {
        if (!glob_match(pattern, m.joint(j).name)) continue;
        ++matched;
        const std::size_t ji = static_cast<std::size_t>(j);
        if (group[ji] >= 0 && group[ji] != static_cast<int>(g)) {
          fail(sg.at, "joint '" + m.joint(j).name + "' is also in " +
                          d_.servos[static_cast<std::size_t>(group[ji])].at.key);
        }
        group[ji] = static_cast<int>(g);
      }
      if (matched == 0) {
        const bool locked =
            std::any_of(d_.locked.begin(), d_.locked.end(),
                        [&](const LockedJoint& l) { return glob_match(pattern, l.name); });
        fail(sg.at,
             "'" + pattern + "' matches no " + (locked ? "unlocked " : "") + "joint of the model");
      }
    }
  }
  const double s = gain_scale();
  for (int j = 0; j < m.num_joints(); ++j) {
    const int g = group[static_cast<std::size_t>(j)];
    if (g < 0) fail(d_.servos_at, "joint '" + m.joint(j).name + "' is in no servo group");
    const ServoGroup& sg = d_.servos[static_cast<std::size_t>(g)];
    Servo v{sg.kp, sg.kd, sg.armature, sg.damping};
    if (!sg.like.empty()) {
      for (const ServoClass& c : kServoClasses) {
        if (sg.like != c.name) continue;
        v.kp = sg.kp >= 0.0 ? sg.kp : s * c.kp;
        v.kd = sg.kd >= 0.0 ? sg.kd : s * c.kd;
        v.armature = sg.armature >= 0.0 ? sg.armature : s * c.armature;
        v.damping = sg.damping >= 0.0 ? sg.damping : s * c.damping;
      }
    }
    servo_.push_back(v);
  }
}

DescribedRobot::Servo DescribedRobot::servo(int j) const {
  return servo_.at(static_cast<std::size_t>(j));
}

Vector3d DescribedRobot::planner_inertia() const {
  if (d_.planner_inertia.allFinite()) return d_.planner_inertia;
  return inertia_.diagonal();
}

double DescribedRobot::fit_com_height() const {
  return std::isfinite(d_.motion_fit.com_height) ? d_.motion_fit.com_height : com_height_;
}

double DescribedRobot::fit_foot_spacing() const {
  if (std::isfinite(d_.motion_fit.foot_spacing)) return d_.motion_fit.foot_spacing;
  Kinematics kin(*model_, false);
  Configuration c(model_->num_joints());
  c.joints = posture_;
  kin.update(c);
  const Vector3d l = kin.frame_pose(model_->find_frame(d_.limbs[0].end.name)).position;
  const Vector3d r = kin.frame_pose(model_->find_frame(d_.limbs[1].end.name)).position;
  return std::abs(l.y() - r.y());
}

double DescribedRobot::fit_hand_height_offset() const {
  if (std::isfinite(d_.motion_fit.hand_height_offset)) return d_.motion_fit.hand_height_offset;
  return fit_com_height() - kMotionComHeight;
}

double DescribedRobot::fit_grasp_height_offset() const {
  const double v = d_.motion_fit.grasp_height_offset;
  return std::isfinite(v) ? v : fit_hand_height_offset();
}

double DescribedRobot::fit_grasp_lateral_offset() const {
  const double v = d_.motion_fit.grasp_lateral_offset;
  return std::isfinite(v) ? v : d_.motion_fit.hand_lateral_offset;
}

double DescribedRobot::fit_grasp_forward_offset() const {
  const double v = d_.motion_fit.grasp_forward_offset;
  return std::isfinite(v) ? v : d_.motion_fit.hand_forward_offset;
}

}  // namespace mcpc::robot
