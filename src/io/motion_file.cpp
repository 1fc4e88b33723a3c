// YAML motion files (format: docs/motion.md). Every error names the 1-based line and the key
// path ("limbs.left_foot[2].end"); unknown keys are errors too, so typos do not pass silently.
#include "mcpc/motion/motion_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <map>
#include <set>
#include <sstream>

#include "mcpc/math/so3.hpp"

namespace mcpc::motion {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

class Parser {
 public:
  explicit Parser(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key,
                         const std::string& msg) const {
    fail_line(at.IsDefined() ? at.Mark().line + 1 : 0, key, msg);
  }
  [[noreturn]] void fail_line(int line, const std::string& key, const std::string& msg) const {
    if (line < 0) line = 0;
    std::ostringstream os;
    os << source_ << ":" << line << ": " << key << ": " << msg;
    throw MotionFileError(os.str(), line, key);
  }

  void require_map(const YAML::Node& n, const std::string& key) const {
    if (!n.IsMap()) fail(n, key, "must be a map");
  }

  void check_keys(const YAML::Node& map, const std::string& path,
                  std::initializer_list<const char*> allowed) const {
    check_unique(map, path);
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      bool found = false;
      for (const char* a : allowed)
        found = found || k == a;
      if (!found) fail(it->first, join(path, k), "unknown key");
    }
  }

  // yaml-cpp keeps both entries of a repeated key and map[key] returns the first, so the second
  // was ignored without a word.
  void check_unique(const YAML::Node& map, const std::string& path) const {
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (!seen.insert(k).second) fail(it->first, join(path, k), "duplicate key");
    }
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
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

  // An integer in [lo, hi]: the value is checked before any cast (1e300 or -1e19 cast to int
  // is undefined behaviour) and must be integral (3.99 was silently truncated to 3).
  int integer(const YAML::Node& map, const std::string& path, const char* key, int def, int lo,
              int hi) const {
    const YAML::Node n = map[key];
    if (!n) return def;
    const double v = to_double(n, join(path, key));
    std::ostringstream os;
    if (!(v >= lo && v <= hi)) {
      os << "must be an integer in [" << lo << ", " << hi << "], got " << n.Scalar();
      fail(n, join(path, key), os.str());
    }
    if (v != std::floor(v)) {
      os << "must be an integer, got " << n.Scalar();
      fail(n, join(path, key), os.str());
    }
    return static_cast<int>(v);
  }

  double positive(const YAML::Node& map, const std::string& path, const char* key, double def,
                  bool required = false) const {
    const double v = number(map, path, key, def, required);
    if (!(v > 0.0)) {
      std::ostringstream os;
      os << "must be > 0, got " << v;
      fail(map[key] ? map[key] : map, join(path, key), os.str());
    }
    return v;
  }

  bool boolean(const YAML::Node& map, const std::string& path, const char* key, bool def) const {
    const YAML::Node n = map[key];
    if (!n) return def;
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(n, join(path, key), "must be true or false");
    }
  }

  std::string text(const YAML::Node& map, const std::string& path, const char* key,
                   const std::string& def) const {
    const YAML::Node n = map[key];
    if (!n) return def;
    if (!n.IsScalar()) fail(n, join(path, key), "must be a string");
    return n.Scalar();
  }

  template <int N>
  Eigen::Matrix<double, N, 1> vec(const YAML::Node& map, const std::string& path, const char* key,
                                  const Eigen::Matrix<double, N, 1>& def,
                                  bool required = false) const {
    const YAML::Node n = map[key];
    if (!n) {
      if (required) fail(map, join(path, key), "missing (required)");
      return def;
    }
    return vec_node<N>(n, join(path, key));
  }

  template <int N>
  Eigen::Matrix<double, N, 1> vec_node(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence() || n.size() != static_cast<size_t>(N)) {
      fail(n, key, "must be a list of " + std::to_string(N) + " numbers");
    }
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i)
      v(i) = to_double(n[static_cast<size_t>(i)], key);
    return v;
  }

  // ---- defaults ---------------------------------------------------------------------------
  struct Defaults {
    double mu = 0.6;
    double margin = 0.0;
    Eigen::Vector2d size = Eigen::Vector2d(0.24, 0.14);
    double swing_height = 0.1;
    double grasp_radius = 0.02;
    double grasp_width = 0.08;
    int grasp_points = 4;
  };

  Defaults defaults(const YAML::Node& n) const {
    Defaults d;
    if (!n) return d;
    require_map(n, "defaults");
    check_keys(
        n, "defaults",
        {"mu", "margin", "size", "swing_height", "grasp_radius", "grasp_width", "grasp_points"});
    d.mu = positive(n, "defaults", "mu", d.mu);
    d.margin = number(n, "defaults", "margin", d.margin);
    if (d.margin < 0.0) fail(n["margin"], "defaults.margin", "must be >= 0");
    d.size = vec<2>(n, "defaults", "size", d.size);
    if (!(d.size.minCoeff() > 0.0)) fail(n["size"], "defaults.size", "must be > 0");
    d.swing_height = number(n, "defaults", "swing_height", d.swing_height);
    if (d.swing_height < 0.0) fail(n["swing_height"], "defaults.swing_height", "must be >= 0");
    d.grasp_radius = positive(n, "defaults", "grasp_radius", d.grasp_radius);
    d.grasp_width = number(n, "defaults", "grasp_width", d.grasp_width);
    if (d.grasp_width < 0.0) fail(n["grasp_width"], "defaults.grasp_width", "must be >= 0");
    d.grasp_points = integer(n, "defaults", "grasp_points", d.grasp_points, 3, 4);
    return d;
  }

  // ---- contacts ---------------------------------------------------------------------------
  Matrix3d rotation(const YAML::Node& map, const std::string& path) const {
    const bool deg = static_cast<bool>(map["rpy_deg"]);
    if (deg && map["rpy"]) fail(map["rpy"], join(path, "rpy"), "give rpy or rpy_deg, not both");
    const Vector3d rpy = deg ? Vector3d(vec<3>(map, path, "rpy_deg", Vector3d::Zero()) * kDeg)
                             : vec<3>(map, path, "rpy", Vector3d::Zero());
    return so3::from_euler_zyx(rpy);
  }

  ContactSpec contact(const YAML::Node& n, const std::string& path, const Defaults& d) const {
    require_map(n, path);
    check_keys(n, path,
               {"kind", "position", "rpy", "rpy_deg", "mu", "margin", "size", "centre", "vertices",
                "radius", "width", "points_around", "moving", "free_rotation"});
    Pose pose;
    pose.position = vec<3>(n, path, "position", Vector3d::Zero(), true);
    pose.rotation = rotation(n, path);
    const double mu = positive(n, path, "mu", d.mu);
    const std::string kind = text(n, path, "kind", "surface");
    ContactSpec c;
    try {
      if (kind == "surface") {
        const double margin = number(n, path, "margin", d.margin);
        if (n["vertices"]) {
          if (n["size"]) fail(n["size"], join(path, "size"), "give size or vertices, not both");
          const YAML::Node vs = n["vertices"];
          const std::string vk = join(path, "vertices");
          if (!vs.IsSequence() || vs.size() < 3 || vs.size() > kMaxContactVertices) {
            fail(vs, vk, "must be a list of 3 to 8 [x, y] points");
          }
          c.kind = ContactKind::kSurface;
          c.pose = pose;
          c.friction = mu;
          c.inner_margin = margin;
          c.num_vertices = static_cast<int>(vs.size());
          for (size_t i = 0; i < vs.size(); ++i) {
            const Eigen::Vector2d p = vec_node<2>(vs[i], vk);
            c.vertex_frames[i].position = Vector3d(p.x(), p.y(), 0.0);
          }
        } else {
          const Eigen::Vector2d size = vec<2>(n, path, "size", d.size);
          const Eigen::Vector2d centre = vec<2>(n, path, "centre", Eigen::Vector2d::Zero());
          c = make_rectangle_contact(pose, size.x(), size.y(), mu, margin, centre.x(), centre.y());
        }
      } else if (kind == "grasp") {
        const double radius = positive(n, path, "radius", d.grasp_radius);
        const double width = number(n, path, "width", d.grasp_width);
        const int points = integer(n, path, "points_around", d.grasp_points, 3, 4);
        c = make_grasp_contact(pose, radius, width, points, mu);
      } else {
        fail(n["kind"], join(path, "kind"), "must be surface or grasp, got '" + kind + "'");
      }
      if (const YAML::Node m = n["moving"]) {
        const std::string mp = join(path, "moving");
        require_map(m, mp);
        check_keys(m, mp, {"translation", "rotation_deg", "period", "phase_deg"});
        c.motion.translation_amplitude = vec<3>(m, mp, "translation", Vector3d::Zero());
        c.motion.rotation_amplitude = vec<3>(m, mp, "rotation_deg", Vector3d::Zero()) * kDeg;
        c.motion.period = positive(m, mp, "period", 0.0, true);
        c.motion.phase = number(m, mp, "phase_deg", 0.0) * kDeg;
      }
      c.free_rotation = boolean(n, path, "free_rotation", false);
      c.validate();
    } catch (const ContactSpecError& e) {
      fail_contact(n, path, e);
    } catch (const std::invalid_argument& e) {
      fail(n, path, e.what());
    }
    return c;
  }

  // A ContactSpec field that failed its checks, reported at the key of the file its value came
  // from ("contacts.a.margin", line of the value), or, for a value the contact took from
  // 'defaults', at the contact with the defaults key named.
  [[noreturn]] void fail_contact(const YAML::Node& n, const std::string& path,
                                 const ContactSpecError& e) const {
    struct Source {
      const char* field;        // ContactSpecError::field()
      const char* key;          // key in the contact's map
      const char* default_key;  // where the value comes from when the contact does not give it
    };
    static constexpr Source kSources[] = {
        {"friction", "mu", "defaults.mu"},
        {"inner_margin", "margin", "defaults.margin"},
        {"size_x", "size", "defaults.size"},
        {"size_y", "size", "defaults.size"},
        {"radius", "radius", "defaults.grasp_radius"},
        {"width", "width", "defaults.grasp_width"},
        {"points_around", "points_around", "defaults.grasp_points"},
        {"pose.position", "position", nullptr},
        {"motion.period", "moving.period", nullptr},
        {"motion.rotation_amplitude", "moving.rotation_deg", nullptr},
        {"motion.translation_amplitude", "moving.translation", nullptr},
        {"motion", "moving", nullptr},
    };
    const std::string& field = e.field();
    std::string key;
    const char* default_key = nullptr;
    if (field.rfind("vertex_frames", 0) == 0 || field == "num_vertices") {
      key = n["vertices"] ? "vertices" : "size";
    } else if (field == "pose.rotation") {
      key = n["rpy_deg"] ? "rpy_deg" : "rpy";
    } else {
      for (const Source& s : kSources) {
        if (field == s.field) {
          key = s.key;
          default_key = s.default_key;
        }
      }
    }
    if (key.empty()) fail(n, path, e.what());
    YAML::Node at(n);  // walk "moving.period" down the maps; reset() rebinds, = would assign
    bool present = true;
    for (std::size_t b = 0; present && b < key.size();) {
      const std::size_t d = std::min(key.find('.', b), key.size());
      const std::string part = key.substr(b, d - b);
      present = at.IsMap() && static_cast<bool>(at[part]);
      if (present) at.reset(at[part]);
      b = d + 1;
    }
    if (present) fail(at, join(path, key), e.what());
    std::string msg = e.what();
    if (default_key != nullptr) msg += std::string(" (the value of ") + default_key + ")";
    fail(n, join(path, key), msg);
  }

  // ---- reference --------------------------------------------------------------------------
  ReferenceRuleParams reference(const YAML::Node& n) const {
    ReferenceRuleParams r;
    if (!n) return r;
    const std::string p = "reference";
    require_map(n, p);
    check_keys(n, p,
               {"rule", "vertical_offset", "inward_offset", "ladder_centre", "ladder_forward",
                "ladder_behind", "ladder_forward_offset", "ladder_offset_on_hand_swing_only",
                "euler_keyframes"});
    const std::string rule = text(n, p, "rule", "support_centre");
    if (rule == "support_centre") {
      r.horizontal = HorizontalRule::kSupportCentre;
    } else if (rule == "handrail_inward") {
      r.horizontal = HorizontalRule::kHandrailInward;
    } else if (rule == "ladder") {
      r.horizontal = HorizontalRule::kLadder;
    } else {
      fail(n["rule"], "reference.rule",
           "must be support_centre, handrail_inward or ladder, got '" + rule + "'");
    }
    r.vertical_offset = number(n, p, "vertical_offset", r.vertical_offset);
    r.inward_offset = number(n, p, "inward_offset", r.inward_offset);
    r.ladder_centre = vec<2>(n, p, "ladder_centre", r.ladder_centre);
    r.ladder_forward = vec<2>(n, p, "ladder_forward", r.ladder_forward);
    if (r.ladder_forward.norm() < 1e-9) {
      fail(n["ladder_forward"], "reference.ladder_forward", "must be a nonzero direction");
    }
    r.ladder_behind = number(n, p, "ladder_behind", r.ladder_behind);
    r.ladder_forward_offset = number(n, p, "ladder_forward_offset", r.ladder_forward_offset);
    r.ladder_offset_on_hand_swing_only =
        boolean(n, p, "ladder_offset_on_hand_swing_only", r.ladder_offset_on_hand_swing_only);
    if (const YAML::Node ks = n["euler_keyframes"]) {
      const std::string kp = "reference.euler_keyframes";
      if (!ks.IsSequence()) fail(ks, kp, "must be a list of {t, rpy_deg} maps");
      for (size_t i = 0; i < ks.size(); ++i) {
        const std::string ip = kp + "[" + std::to_string(i) + "]";
        const YAML::Node k = ks[i];
        require_map(k, ip);
        check_keys(k, ip, {"t", "rpy", "rpy_deg"});
        EulerKeyframe e;
        e.time = number(k, ip, "t", 0.0, true);
        if (k["rpy_deg"]) {
          e.euler = vec<3>(k, ip, "rpy_deg", Vector3d::Zero()) * kDeg;
        } else {
          e.euler = vec<3>(k, ip, "rpy", Vector3d::Zero(), true);
        }
        if (!r.euler_keyframes.empty() && !(e.time > r.euler_keyframes.back().time)) {
          fail(k["t"], ip + ".t", "keyframe times must increase");
        }
        r.euler_keyframes.push_back(e);
      }
    }
    try {
      r.validate();
    } catch (const std::invalid_argument& e) {
      fail(n, p, e.what());
    }
    return r;
  }

  // ---- controller settings ----------------------------------------------------------------
  ControllerSettings controller(const YAML::Node& n) const {
    ControllerSettings c;
    if (!n) return c;
    const std::string p = "controller";
    require_map(n, p);
    check_keys(n, p, {"preset", "hand_contact_kd", "feedback_kp", "feedback_kd"});
    const std::string preset = text(n, p, "preset", "default");
    if (preset == "default") {
      c.preset = ControllerSettings::Preset::kDefault;
    } else if (preset == "ladder") {
      c.preset = ControllerSettings::Preset::kLadder;
    } else if (preset == "wall") {
      c.preset = ControllerSettings::Preset::kWall;
    } else {
      fail(n["preset"], "controller.preset",
           "must be default, ladder or wall, got '" + preset + "'");
    }
    if (n["hand_contact_kd"]) c.hand_contact_kd = positive(n, p, "hand_contact_kd", 0.0);
    for (const char* key : {"feedback_kp", "feedback_kd"}) {
      if (!n[key]) continue;
      const Vector6d g = vec<6>(n, p, key, Vector6d::Zero());
      if ((g.array() < 0.0).any()) fail(n[key], join(p, key), "gains must be >= 0");
      std::array<double, 6>& out =
          std::string(key) == "feedback_kp" ? c.feedback_kp : c.feedback_kd;
      for (int i = 0; i < 6; ++i)
        out[static_cast<std::size_t>(i)] = g(i);
    }
    return c;
  }

  // ---- the whole file ---------------------------------------------------------------------
  Motion motion(const YAML::Node& root) const {
    if (!root.IsMap()) fail(root, "(root)", "a motion file is a map");
    check_keys(root, "",
               {"name", "description", "centroidal_only", "controller", "defaults", "reference",
                "contacts", "limbs"});
    Motion m;
    m.name = text(root, "", "name", "");
    m.description = text(root, "", "description", "");
    m.centroidal_only = boolean(root, "", "centroidal_only", false);
    m.controller = controller(root["controller"]);
    const Defaults d = defaults(root["defaults"]);
    m.reference = reference(root["reference"]);

    std::map<std::string, ContactSpec> named;
    if (const YAML::Node cs = root["contacts"]) {
      require_map(cs, "contacts");
      check_unique(cs, "contacts");
      for (auto it = cs.begin(); it != cs.end(); ++it) {
        const std::string name = it->first.as<std::string>();
        named[name] = contact(it->second, "contacts." + name, d);
      }
    }

    const YAML::Node limbs = root["limbs"];
    if (!limbs) fail(root, "limbs", "missing (required)");
    require_map(limbs, "limbs");
    check_unique(limbs, "limbs");
    std::array<std::vector<int>, kMaxLimbs> lines{};
    for (auto it = limbs.begin(); it != limbs.end(); ++it) {
      const std::string lname = it->first.as<std::string>();
      int limb = -1;
      for (int l = 0; l < kMaxLimbs; ++l) {
        if (lname == limb_name(l)) limb = l;
      }
      const std::string lp = "limbs." + lname;
      if (limb < 0) fail(it->first, lp, "unknown limb (left_foot, right_foot, left_hand, ...)");
      const YAML::Node phases = it->second;
      if (!phases.IsSequence()) fail(phases, lp, "must be a list of phases");
      for (size_t i = 0; i < phases.size(); ++i) {
        const YAML::Node ph = phases[i];
        const std::string pp = lp + "[" + std::to_string(i) + "]";
        require_map(ph, pp);
        check_keys(ph, pp, {"start", "end", "contact", "swing"});
        const double start = number(ph, pp, "start", 0.0, true);
        const double end = number(ph, pp, "end", 0.0, true);
        const bool has_c = static_cast<bool>(ph["contact"]);
        const bool has_s = static_cast<bool>(ph["swing"]);
        if (has_c == has_s) fail(ph, pp, "a phase has exactly one of 'contact' or 'swing'");
        if (has_c) {
          const YAML::Node c = ph["contact"];
          if (c.IsScalar()) {
            auto f = named.find(c.Scalar());
            if (f == named.end()) {
              fail(c, pp + ".contact", "no contact named '" + c.Scalar() + "' in 'contacts'");
            }
            m.sequence.add_contact_phase(limb, start, end, f->second);
          } else {
            m.sequence.add_contact_phase(limb, start, end, contact(c, pp + ".contact", d));
          }
        } else {
          const YAML::Node s = ph["swing"];
          const std::string sp = pp + ".swing";
          SwingParams sw;
          sw.height = d.swing_height;
          if (s.IsMap()) {
            check_keys(s, sp, {"height", "mid_offset"});
            sw.height = number(s, sp, "height", d.swing_height);
            if (sw.height < 0.0) fail(s["height"], sp + ".height", "must be >= 0");
            sw.mid_offset = vec<3>(s, sp, "mid_offset", Vector3d::Zero());
          } else if (!(s.IsScalar() && s.Scalar() == "true")) {
            fail(s, sp, "must be true or a map {height, mid_offset}");
          }
          m.sequence.add_swing_phase(limb, start, end, sw);
        }
        lines[static_cast<size_t>(limb)].push_back(ph.Mark().line + 1);
      }
    }
    try {
      m.sequence.finalize();
    } catch (const SequenceError& e) {
      const int l = e.limb(), i = e.phase_index();
      if (l >= 0 && i >= 0 && static_cast<size_t>(i) < lines[static_cast<size_t>(l)].size()) {
        fail_line(lines[static_cast<size_t>(l)][static_cast<size_t>(i)],
                  std::string("limbs.") + limb_name(l) + "[" + std::to_string(i) + "]", e.what());
      }
      int key_line = 0;  // the line of the 'limbs' key itself
      for (auto it = root.begin(); it != root.end(); ++it) {
        if (it->first.as<std::string>() == "limbs") key_line = it->first.Mark().line + 1;
      }
      fail_line(key_line, "limbs", e.what());
    }
    return m;
  }

 private:
  std::string source_;
};

}  // namespace

Motion load_motion_string(const std::string& yaml, const std::string& source) {
  const Parser parser(source);
  if (yaml.size() > kMaxMotionFileBytes) {
    parser.fail_line(0, "(file)",
                     std::to_string(yaml.size()) + " bytes is more than the " +
                         std::to_string(kMaxMotionFileBytes) + " a motion file may have");
  }
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::ParserException& e) {
    parser.fail_line(e.mark.line + 1, "(syntax)", e.msg);
  }
  try {
    return parser.motion(root);
  } catch (const MotionFileError&) {
    throw;
  } catch (const YAML::Exception& e) {
    parser.fail_line(e.mark.line + 1, "(yaml)", e.msg);
  }
}

Motion load_motion_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    std::string msg = path + ":0: (file): cannot open";
    throw MotionFileError(msg, 0, "(file)");
  }
  // Read at most one byte more than allowed: /dev/zero or a runaway file cannot exhaust memory
  // (load_motion_string reports the size).
  std::string text;
  char chunk[1 << 16];
  while (text.size() <= kMaxMotionFileBytes && in.read(chunk, sizeof(chunk)).gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
  }
  return load_motion_string(text, path);
}

}  // namespace mcpc::motion
