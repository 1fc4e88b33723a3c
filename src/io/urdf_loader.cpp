// URDF loading (urdfdom) and sanity checks of RobotModel.
#include "mcpc/robot/robot_model.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <vector>

namespace mcpc::robot {

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("urdf: " + what); }

bool finite(const Vector3d& v) { return v.allFinite(); }

Pose to_pose(const urdf::Pose& p, const std::string& where) {
  double w = p.rotation.w, x = p.rotation.x, y = p.rotation.y, z = p.rotation.z;
  const Vector3d t(p.position.x, p.position.y, p.position.z);
  if (!std::isfinite(w) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) ||
      !finite(t)) {
    fail(where + ": origin contains NaN or infinite values");
  }
  Eigen::Quaterniond q(w, x, y, z);
  if (q.norm() < 1e-9) fail(where + ": origin has a degenerate rotation");
  q.normalize();
  Pose out;
  out.rotation = q.toRotationMatrix();
  out.position = t;
  return out;
}

/// Mass properties of one URDF link expressed in the link frame.
struct LinkInertial {
  bool present = false;
  double mass = 0.0;
  Vector3d com = Vector3d::Zero();
  Matrix3d inertia = Matrix3d::Zero();
};

// `where`: "link 'name' (line N)", the start of every message.
LinkInertial read_inertial(const urdf::Link& link, const LoadOptions& opt,
                           const std::string& where) {
  LinkInertial li;
  if (!link.inertial) return li;
  const urdf::Inertial& in = *link.inertial;
  li.present = true;
  li.mass = in.mass;
  const Pose origin = to_pose(in.origin, where + " <inertial>");
  Matrix3d i_local;
  i_local << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (!std::isfinite(li.mass) || !i_local.allFinite()) {
    fail(where + ": mass or inertia contains NaN or infinite values");
  }
  if (li.mass < 0.0) {
    std::ostringstream s;
    s << where << ": negative mass " << li.mass;
    fail(s.str());
  }
  if (li.mass > 0.0) {
    const Eigen::SelfAdjointEigenSolver<Matrix3d> es(i_local, Eigen::EigenvaluesOnly);
    const Vector3d ev = es.eigenvalues();
    // Principal moments must be positive and satisfy the triangle inequality of a rigid body.
    const bool triangle = ev(0) + ev(1) >= ev(2) * (1.0 - 1e-9);
    if (ev(0) < opt.min_principal_inertia || !triangle) {
      std::ostringstream s;
      s << where << ": inertia is not positive definite or not physical "
        << "(principal moments " << ev.transpose() << " kg m^2)";
      fail(s.str());
    }
  }
  li.com = origin.position;
  li.inertia = origin.rotation * i_local * origin.rotation.transpose();
  return li;
}

/// Adds mass m2 with CoM c2 and inertia i2 (about c2), all in the same frame, to (m, c, i).
void lump(double& m, Vector3d& c, Matrix3d& i, double m2, const Vector3d& c2, const Matrix3d& i2) {
  const double mt = m + m2;
  if (mt <= 0.0) return;
  const Vector3d ct = (m * c + m2 * c2) / mt;
  auto shift = [](double mass, const Vector3d& d) {
    return Matrix3d(mass * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose()));
  };
  i = i + shift(m, c - ct) + i2 + shift(m2, c2 - ct);
  m = mt;
  c = ct;
}

// Numeric attributes of the URDF elements: element, attribute, number of values. urdfdom drops
// some elements whose numbers it cannot read with only a console message (a NaN or "30,5" mass
// loses the whole <inertial>: the model loaded with 10 kg instead of 40.5), so every one of
// these must be that many complete, finite numbers.
struct NumericAttribute {
  const char* element;
  const char* attribute;
  int count;
};
constexpr NumericAttribute kNumericAttributes[] = {
    {"origin", "xyz", 3},
    {"origin", "rpy", 3},
    {"mass", "value", 1},
    {"inertia", "ixx", 1},
    {"inertia", "ixy", 1},
    {"inertia", "ixz", 1},
    {"inertia", "iyy", 1},
    {"inertia", "iyz", 1},
    {"inertia", "izz", 1},
    {"axis", "xyz", 3},
    {"limit", "lower", 1},
    {"limit", "upper", 1},
    {"limit", "effort", 1},
    {"limit", "velocity", 1},
    {"dynamics", "damping", 1},
    {"dynamics", "friction", 1},
    {"safety_controller", "soft_lower_limit", 1},
    {"safety_controller", "soft_upper_limit", 1},
    {"safety_controller", "k_position", 1},
    {"safety_controller", "k_velocity", 1},
    {"calibration", "rising", 1},
    {"calibration", "falling", 1},
    {"mimic", "multiplier", 1},
    {"mimic", "offset", 1},
    {"box", "size", 3},
    {"cylinder", "radius", 1},
    {"cylinder", "length", 1},
    {"capsule", "radius", 1},
    {"capsule", "length", 1},
    {"sphere", "radius", 1},
    {"mesh", "scale", 3},
    {"color", "rgba", 4},
};

// Parses one token of a space-separated list as a double, independent of the C locale ("30,5"
// is not a number anywhere). False if it is not entirely a number.
bool parse_number(const std::string& tok, double& v) {
  const char* first = tok.data();
  const char* last = tok.data() + tok.size();
  if (first != last && *first == '+') ++first;
  const auto r = std::from_chars(first, last, v);
  return r.ec == std::errc() && r.ptr == last && first != last;
}

// Where the links and joints are in the file (1-based lines of their elements).
struct UrdfLines {
  std::unordered_map<std::string, int> link_line;
  std::unordered_map<std::string, int> joint_line;

  static std::string at(const char* kind, const std::string& name,
                        const std::unordered_map<std::string, int>& lines) {
    const auto it = lines.find(name);
    std::string s = std::string(kind) + " '" + name + "'";
    if (it != lines.end()) s += " (line " + std::to_string(it->second) + ")";
    return s;
  }
  std::string link(const std::string& name) const { return at("link", name, link_line); }
  std::string joint(const std::string& name) const { return at("joint", name, joint_line); }
};

// The structure of the XML, walked the way TinyXML (urdfdom's parser) walks it, but iteratively:
// TinyXML parses and frees nested elements recursively, so 50 000 nested elements (a 350 KB file)
// overflow the stack (SIGSEGV) before any error. Everything the scan skips, TinyXML skips too or
// more (comments to "-->", CDATA to "]]>", other "<!" and "<?" constructs to the first '>'), so
// the depth counted here is at least the depth TinyXML recurses to. A tag the scan cannot read
// (e.g. an unquoted attribute, which TinyXML would accept) is rejected rather than guessed at.
//
// The scan also reads the kinematic tree the way urdfdom will build it (the <joint> children of
// the first top-level <robot>, the link of their first <parent> and <child>) and refuses a link
// that is the child of two joints or a chain of joints that closes a loop. urdfdom links its
// tree with shared pointers from parent to child: a loop keeps itself alive (a leak, found by
// fuzz_urdf), makes the tree walk of the loader endless when a root exists, and a link with two
// parents was loaded twice (its mass counted twice).
class XmlScan {
 public:
  explicit XmlScan(const std::string& xml) : xml_(xml) {}

  /// Lines of the <link> and <joint> elements of <robot> (after run()), for the loader's
  /// messages.
  const UrdfLines& lines() const { return lines_; }

  void run() {
    const std::size_t n = xml_.size();
    std::size_t i = 0;
    int depth = 0;
    int robot = 0;   // 0: no top-level <robot> yet, 1: inside the first one, 2: past it
    int joint = -1;  // joints_ index of the open <joint> child of that <robot>, or -1
    while ((i = xml_.find('<', i)) != std::string::npos) {
      if (starts(i, "<!--")) {
        i = skip_past(i + 4, "-->");
      } else if (starts(i, "<![CDATA[")) {
        i = skip_past(i + 9, "]]>");
      } else if (starts(i, "<!") || starts(i, "<?")) {
        i = skip_past(i + 2, ">");
      } else if (starts(i, "</")) {
        if (depth > 0) --depth;
        if (depth < 2) joint = -1;
        if (depth == 0 && robot == 1) robot = 2;
        i = skip_past(i + 2, ">");
      } else {
        std::size_t end = 0;
        const bool empty = start_tag(i, end);
        if (depth == 0 && robot == 0 && tag_ == "robot") {
          robot = empty ? 2 : 1;
        } else if (depth == 1 && robot == 1 && tag_ == "joint") {
          joints_.push_back(JointEdge{tag_name_, {}, {}, line(i), false, false});
          lines_.joint_line.emplace(tag_name_, joints_.back().line);
          if (!empty) joint = static_cast<int>(joints_.size()) - 1;
        } else if (depth == 1 && robot == 1 && tag_ == "link") {
          lines_.link_line.emplace(tag_name_, line(i));
        } else if (depth == 2 && joint >= 0 && tag_has_link_) {
          JointEdge& e = joints_[static_cast<std::size_t>(joint)];
          if (tag_ == "parent" && !e.has_parent) {
            e.parent = tag_link_;
            e.has_parent = true;
          } else if (tag_ == "child" && !e.has_child) {
            e.child = tag_link_;
            e.has_child = true;
          }
        }
        if (!empty && ++depth > kMaxUrdfDepth) {
          fail("cannot parse: elements nested deeper than " + std::to_string(kMaxUrdfDepth) +
               " at line " + std::to_string(line(i)) + " (URDF nests about 6 deep)");
        }
        i = end;
      }
      if (i >= n) break;
    }
    check_tree();
  }

 private:
  bool starts(std::size_t i, const char* s) const {
    return xml_.compare(i, std::strlen(s), s) == 0;
  }
  // Position after the next `end`, or the end of the text (the parser reports the truncation).
  std::size_t skip_past(std::size_t i, const char* end) const {
    const std::size_t p = xml_.find(end, i);
    return p == std::string::npos ? xml_.size() : p + std::strlen(end);
  }
  int line(std::size_t pos) const {
    return 1 +
           static_cast<int>(std::count(xml_.begin(), xml_.begin() + static_cast<long>(pos), '\n'));
  }
  static bool space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

  // An attribute value as TinyXML delivers it: the five named entities and numeric character
  // references replaced (UTF-8), anything else kept as written.
  static std::string decoded(const std::string& v) {
    static constexpr std::pair<const char*, char> kNamed[] = {
        {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
    std::string out;
    std::size_t k = 0;
    while (k < v.size()) {
      if (v[k] != '&') {
        out += v[k++];
        continue;
      }
      bool done = false;
      for (const auto& [entity, c] : kNamed) {
        if (v.compare(k, std::strlen(entity), entity) == 0) {
          out += c;
          k += std::strlen(entity);
          done = true;
          break;
        }
      }
      const std::size_t semi = v.find(';', k);
      if (!done && k + 2 < v.size() && v[k + 1] == '#' && semi != std::string::npos) {
        const bool hex = v[k + 2] == 'x';
        const char* first = v.data() + k + (hex ? 3 : 2);
        unsigned long cp = 0;
        const auto r = std::from_chars(first, v.data() + semi, cp, hex ? 16 : 10);
        if (r.ec == std::errc() && r.ptr == v.data() + semi && first != r.ptr && cp < 0x110000) {
          append_utf8(out, cp);
          k = semi + 1;
          done = true;
        }
      }
      if (!done) out += v[k++];
    }
    return out;
  }
  static void append_utf8(std::string& out, unsigned long cp) {
    auto byte = [&](unsigned long b) { out += static_cast<char>(static_cast<unsigned char>(b)); };
    if (cp < 0x80) {
      byte(cp);
    } else if (cp < 0x800) {
      byte(0xC0 | (cp >> 6));
      byte(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      byte(0xE0 | (cp >> 12));
      byte(0x80 | ((cp >> 6) & 0x3F));
      byte(0x80 | (cp & 0x3F));
    } else {
      byte(0xF0 | (cp >> 18));
      byte(0x80 | ((cp >> 12) & 0x3F));
      byte(0x80 | ((cp >> 6) & 0x3F));
      byte(0x80 | (cp & 0x3F));
    }
  }

  // One <joint> of the tree: its name, the links of its first <parent> and <child>, its line.
  struct JointEdge {
    std::string name;
    std::string parent;
    std::string child;
    int line = 0;
    bool has_parent = false;
    bool has_child = false;
  };

  // Every link the child of at most one joint, and no joint chain that returns to its start.
  void check_tree() const {
    std::unordered_map<std::string, int> index;
    std::vector<int> parent;  // link -> parent link (-1: none)
    std::vector<int> via;     // link -> joint that has it as child (-1: none)
    auto id = [&](const std::string& name) {
      const auto [it, inserted] = index.emplace(name, static_cast<int>(parent.size()));
      if (inserted) {
        parent.push_back(-1);
        via.push_back(-1);
      }
      return it->second;
    };
    auto where = [&](int j) {
      const JointEdge& e = joints_[static_cast<std::size_t>(j)];
      return "joint '" + e.name + "' (line " + std::to_string(e.line) + ")";
    };
    for (std::size_t k = 0; k < joints_.size(); ++k) {
      const JointEdge& e = joints_[k];
      if (!e.has_parent || !e.has_child) continue;  // urdfdom reports it
      const int p = id(e.parent);
      const int c = id(e.child);
      const int j = static_cast<int>(k);
      if (via[static_cast<std::size_t>(c)] >= 0) {
        fail("link '" + e.child + "' is the child of " + where(via[static_cast<std::size_t>(c)]) +
             " and of " + where(j) + " (a URDF is a tree: one parent joint per link)");
      }
      via[static_cast<std::size_t>(c)] = j;
      parent[static_cast<std::size_t>(c)] = p;
    }
    // Follow the parents from every link: 0 unseen, 1 on the current chain, 2 leads to a root.
    std::vector<unsigned char> state(parent.size(), 0);
    for (std::size_t start = 0; start < parent.size(); ++start) {
      int v = static_cast<int>(start);
      while (v >= 0 && state[static_cast<std::size_t>(v)] == 0) {
        state[static_cast<std::size_t>(v)] = 1;
        v = parent[static_cast<std::size_t>(v)];
      }
      if (v >= 0 && state[static_cast<std::size_t>(v)] == 1) {
        const JointEdge& e = joints_[static_cast<std::size_t>(via[static_cast<std::size_t>(v)])];
        fail(where(via[static_cast<std::size_t>(v)]) + " closes a kinematic loop: link '" +
             e.child + "' is its own ancestor (a URDF is a tree)");
      }
      for (v = static_cast<int>(start); v >= 0 && state[static_cast<std::size_t>(v)] == 1;
           v = parent[static_cast<std::size_t>(v)]) {
        state[static_cast<std::size_t>(v)] = 2;
      }
    }
  }

  // Reads the start tag at `open` ('<'); `end` is the position after its '>'. True for "<x/>".
  // The element name, and its "name" and "link" attributes (decoded), are left in tag_*.
  bool start_tag(std::size_t open, std::size_t& end) {
    const std::size_t n = xml_.size();
    std::size_t i = open + 1;
    while (i < n && !space(xml_[i]) && xml_[i] != '/' && xml_[i] != '>')
      ++i;
    const std::string element = xml_.substr(open + 1, i - open - 1);
    tag_ = element;
    tag_name_.clear();
    tag_link_.clear();
    tag_has_link_ = false;
    while (true) {
      while (i < n && space(xml_[i]))
        ++i;
      if (i >= n) {  // truncated: TinyXML fails here, nothing deeper is parsed
        end = n;
        return true;
      }
      if (xml_[i] == '>') {
        end = i + 1;
        return false;
      }
      if (xml_[i] == '/' && i + 1 < n && xml_[i + 1] == '>') {
        end = i + 2;
        return true;
      }
      // name = "value" or name = 'value'
      const std::size_t name0 = i;
      while (i < n && !space(xml_[i]) && xml_[i] != '=' && xml_[i] != '/' && xml_[i] != '>')
        ++i;
      const std::size_t name1 = i;
      while (i < n && space(xml_[i]))
        ++i;
      if (name1 == name0 || i >= n || xml_[i] != '=') malformed(open);
      ++i;
      while (i < n && space(xml_[i]))
        ++i;
      if (i >= n || (xml_[i] != '"' && xml_[i] != '\'')) malformed(open);
      const std::size_t close = xml_.find(xml_[i], i + 1);
      if (close == std::string::npos) {
        end = n;
        return true;
      }
      const std::string name = xml_.substr(name0, name1 - name0);
      const std::string value = xml_.substr(i + 1, close - i - 1);
      check_attribute(open, element, name, value);
      if (name == "name") tag_name_ = decoded(value);
      if (name == "link") {
        tag_link_ = decoded(value);
        tag_has_link_ = true;
      }
      i = close + 1;
    }
  }

  // The attribute `name`="value" of <element> at `open`: see kNumericAttributes.
  void check_attribute(std::size_t open, const std::string& element, const std::string& name,
                       const std::string& value) const {
    for (const NumericAttribute& a : kNumericAttributes) {
      if (element != a.element || name != a.attribute) continue;
      std::size_t k = 0;
      int count = 0;
      while (true) {  // urdfdom splits the list at spaces only: "0\t1" is one bad token
        while (k < value.size() && value[k] == ' ')
          ++k;
        if (k >= value.size()) break;
        std::size_t e = k;
        while (e < value.size() && value[e] != ' ')
          ++e;
        double v = 0.0;
        const std::string where = "attribute " + name + "=\"" + value + "\" of <" + element +
                                  "> at line " + std::to_string(line(open));
        if (!parse_number(value.substr(k, e - k), v)) fail(where + " is not a number");
        if (!std::isfinite(v)) fail(where + " contains NaN or infinite values");
        ++count;
        k = e;
      }
      if (count != a.count) {
        fail("attribute " + name + "=\"" + value + "\" of <" + element + "> at line " +
             std::to_string(line(open)) + " has " + std::to_string(count) + " numbers, " +
             std::to_string(a.count) + " expected");
      }
      return;
    }
  }

  [[noreturn]] void malformed(std::size_t open) const {
    fail("cannot parse: malformed tag at line " + std::to_string(line(open)) +
         " (attributes are name=\"value\")");
  }

  const std::string& xml_;
  std::string tag_;
  std::string tag_name_;
  std::string tag_link_;
  bool tag_has_link_ = false;
  std::vector<JointEdge> joints_;
  UrdfLines lines_;
};

UrdfLines check_xml(const std::string& xml) {
  if (xml.size() > kMaxUrdfBytes) {
    fail("cannot parse: " + std::to_string(xml.size()) + " bytes is more than the " +
         std::to_string(kMaxUrdfBytes) + " a URDF may have");
  }
  XmlScan scan(xml);
  scan.run();
  return scan.lines();
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open");
  // Read at most one byte more than allowed: /dev/zero or a runaway file cannot exhaust memory.
  std::string s;
  char chunk[1 << 16];
  while (s.size() <= kMaxUrdfBytes && in.read(chunk, sizeof(chunk)).gcount() > 0) {
    s.append(chunk, static_cast<std::size_t>(in.gcount()));
  }
  if (s.size() > kMaxUrdfBytes) {
    fail("cannot parse: larger than the " + std::to_string(kMaxUrdfBytes) +
         " bytes a URDF may have");
  }
  return s;
}

}  // namespace

class UrdfLoader {
 public:
  // The options are the caller's, not the file's: checked before the file is read.
  static void check_options(const LoadOptions& opt) { opt.validate(); }

  // Every message about a link or joint names it with its line (UrdfLines).
  static RobotModel load(const urdf::ModelInterfaceSharedPtr& urdf_model, const LoadOptions& opt,
                         const UrdfLines& lines) {
    if (!urdf_model) fail("parse error (see urdfdom's message above)");
    RobotModel m;
    m.name_ = urdf_model->getName();
    urdf::LinkConstSharedPtr root = urdf_model->getRoot();
    if (!root) fail("no root link");
    // An attachment root: a root link without mass whose one child joint is floating or fixed
    // (the "world" or "base_link" that some exporters put above the pelvis) is no body of the
    // robot: its child is the floating base, and the root stays a frame of it. A floating joint
    // anywhere else is refused below.
    urdf::LinkConstSharedPtr attachment;
    Pose attachment_in_base;
    if ((!root->inertial || !(root->inertial->mass > 0.0)) && root->child_joints.size() == 1 &&
        (root->child_joints[0]->type == urdf::Joint::FLOATING ||
         root->child_joints[0]->type == urdf::Joint::FIXED)) {
      const urdf::JointConstSharedPtr& j = root->child_joints[0];
      const urdf::LinkConstSharedPtr child = urdf_model->getLink(j->child_link_name);
      if (!child) fail(lines.joint(j->name) + ": unknown child link");
      attachment = root;
      attachment_in_base =
          to_pose(j->parent_to_joint_origin_transform, lines.joint(j->name)).inverse();
      root = child;
    }
    // Depth-first traversal: parents before children, each subtree contiguous.
    struct Item {
      urdf::LinkConstSharedPtr link;
      int body;      // body this link belongs to (-1: it starts a new body)
      Pose in_body;  // link frame in that body's frame
      int parent_frame;
    };
    std::vector<Item> stack{{root, -1, Pose{}, -1}};
    std::vector<bool> lock_used(opt.locked_joints.size(), false);
    auto locked = [&](const std::string& name) -> const LockedJoint* {
      for (std::size_t k = 0; k < opt.locked_joints.size(); ++k) {
        if (opt.locked_joints[k].name == name) {
          lock_used[k] = true;
          return &opt.locked_joints[k];
        }
      }
      return nullptr;
    };
    std::vector<LinkInertial> inertials;
    while (!stack.empty()) {
      Item it = stack.back();
      stack.pop_back();
      const urdf::Link& link = *it.link;
      // Each link once (XmlScan refuses loops and second parents before urdfdom; this bound
      // keeps the walk finite whatever urdfdom built).
      if (m.frames_.size() >= urdf_model->links_.size()) {
        fail(lines.link(link.name) + " is reached twice: the joints do not form a tree");
      }
      const urdf::JointConstSharedPtr pj = it.link == root ? nullptr : link.parent_joint;
      int body = it.body;
      Pose in_body = it.in_body;
      const LockedJoint* lock = pj ? locked(pj->name) : nullptr;
      if (lock != nullptr) {
        if (pj->type == urdf::Joint::FIXED) {
          fail(lines.joint(pj->name) + ": is fixed already and cannot be locked");
        }
        Vector3d axis(pj->axis.x, pj->axis.y, pj->axis.z);
        if (!finite(axis) || axis.norm() < 1e-9) fail(lines.joint(pj->name) + ": zero axis");
        axis.normalize();
        const bool bounded = pj->type != urdf::Joint::CONTINUOUS && pj->limits;
        if (!std::isfinite(lock->value) ||
            (bounded && (lock->value < pj->limits->lower || lock->value > pj->limits->upper))) {
          std::ostringstream s;
          s << lines.joint(pj->name) << ": locked at " << lock->value << ", outside its limits";
          if (bounded) s << " [" << pj->limits->lower << ", " << pj->limits->upper << "]";
          fail(s.str());
        }
        Pose motion;
        if (pj->type == urdf::Joint::PRISMATIC) {
          motion.position = lock->value * axis;
        } else {
          motion.rotation = Eigen::AngleAxisd(lock->value, axis).toRotationMatrix();
        }
        in_body = in_body * motion;  // stays in the parent's body like a fixed joint
      } else if (!pj) {              // root: the floating base
        body = 0;
        m.bodies_.push_back(Body{});
        m.body_names_.push_back(link.name);
      } else if (pj->type == urdf::Joint::FIXED) {
        // stays in the parent's body; in_body already composed by the parent
      } else if (pj->type == urdf::Joint::REVOLUTE || pj->type == urdf::Joint::CONTINUOUS ||
                 pj->type == urdf::Joint::PRISMATIC) {
        Body b;
        b.parent = body;
        b.placement = in_body;  // parent body -> joint frame (= child link frame at q = 0)
        Vector3d axis(pj->axis.x, pj->axis.y, pj->axis.z);
        if (!finite(axis)) fail(lines.joint(pj->name) + ": axis contains NaN");
        if (axis.norm() < 1e-9) fail(lines.joint(pj->name) + ": zero axis");
        b.axis = axis.normalized();
        b.type = pj->type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
        Joint j;
        j.name = pj->name;
        j.type = b.type;
        j.axis = b.axis;
        if (pj->type != urdf::Joint::CONTINUOUS) {
          if (!pj->limits) fail(lines.joint(pj->name) + ": missing <limit>");
          j.lower = pj->limits->lower;
          j.upper = pj->limits->upper;
          if (!std::isfinite(j.lower) || !std::isfinite(j.upper) || j.lower > j.upper) {
            std::ostringstream s;
            s << lines.joint(pj->name) << ": invalid limits [" << j.lower << ", " << j.upper << "]";
            fail(s.str());
          }
        }
        if (pj->limits) {
          const double v = pj->limits->velocity, e = pj->limits->effort;
          if (std::isnan(v) || std::isnan(e) || v < 0.0 || e < 0.0) {
            std::ostringstream s;
            s << lines.joint(pj->name) << ": invalid velocity " << v << " or effort " << e;
            fail(s.str());
          }
          // URDF requires both; 0 means "not given" here and leaves the limit infinite.
          if (v > 0.0) j.velocity = v;
          if (e > 0.0) j.effort = e;
        }
        if (pj->dynamics) j.damping = pj->dynamics->damping;
        body = static_cast<int>(m.bodies_.size());
        j.body = body;
        m.bodies_.push_back(b);
        m.body_names_.push_back(link.name);
        m.joints_.push_back(j);
        in_body = Pose{};
      } else {
        fail(lines.joint(pj->name) +
             ": unsupported type (only revolute, continuous, prismatic and fixed joints; the "
             "floating base is the root link, or the child of a massless root link by a "
             "floating or fixed joint)");
      }
      Frame f;
      f.name = link.name;
      f.body = body;
      f.placement = in_body;
      f.parent = it.parent_frame;
      const int frame_index = static_cast<int>(m.frames_.size());
      const LinkInertial li = read_inertial(link, opt, lines.link(link.name));
      f.has_inertial = li.present;
      f.mass = li.mass;
      f.com = li.com;
      f.inertia = li.inertia;
      if (li.present && li.mass > 0.0) {
        Body& b = m.bodies_[static_cast<std::size_t>(body)];
        lump(b.mass, b.com, b.inertia, li.mass, in_body.act(li.com),
             in_body.rotation * li.inertia * in_body.rotation.transpose());
      }
      m.frames_.push_back(f);
      // Children in reverse so that the first child is processed first.
      for (auto c = link.child_joints.rbegin(); c != link.child_joints.rend(); ++c) {
        const urdf::JointConstSharedPtr& cj = *c;
        const urdf::LinkConstSharedPtr child = urdf_model->getLink(cj->child_link_name);
        if (!child) fail(lines.joint(cj->name) + ": unknown child link");
        const Pose origin = to_pose(cj->parent_to_joint_origin_transform, lines.joint(cj->name));
        stack.push_back(Item{child, body, in_body * origin, frame_index});
      }
    }
    if (attachment) {
      Frame f;
      f.name = attachment->name;
      f.body = 0;
      f.placement = attachment_in_base;
      f.parent = 0;  // the base link's frame, the first of the walk
      m.frames_.push_back(f);
    }
    // Per-body checks.
    m.total_mass_ = 0.0;
    for (std::size_t b = 0; b < m.bodies_.size(); ++b) {
      const Body& body = m.bodies_[b];
      if (!std::isfinite(body.mass) || !body.com.allFinite() || !body.inertia.allFinite()) {
        std::ostringstream s;
        s << lines.link(m.body_names_[b]) << ": mass properties overflow (" << body.mass
          << " kg including fixed children)";
        fail(s.str());
      }
      if (!(body.mass >= opt.min_body_mass)) {
        std::ostringstream s;
        s << lines.link(m.body_names_[b]) << ": missing or zero mass (" << body.mass
          << " kg including fixed children); every moving link and the base need mass (a dummy "
             "link between two joints: give it a small <inertial> in the URDF, e.g. 1 % of the "
             "next link's, or make one of the two joints rigid with the description's lock)";
        fail(s.str());
      }
      m.total_mass_ += body.mass;
    }
    if (!std::isfinite(m.total_mass_)) fail("total mass overflows (a link mass is too large)");
    if (opt.expected_total_mass > 0.0 && std::abs(m.total_mass_ - opt.expected_total_mass) >
                                             opt.total_mass_tolerance * opt.expected_total_mass) {
      std::ostringstream s;
      s << "total mass " << m.total_mass_ << " kg is far from the expected "
        << opt.expected_total_mass << " kg (tolerance " << 100.0 * opt.total_mass_tolerance
        << " %)";
      fail(s.str());
    }
    for (std::size_t k = 0; k < opt.locked_joints.size(); ++k) {
      if (!lock_used[k]) fail("locked joint '" + opt.locked_joints[k].name + "' is not a joint");
    }
    for (const ExtraFrame& e : opt.extra_frames) {
      if (m.find_frame(e.name) >= 0) {
        fail("extra frame '" + e.name + "' is already a frame (a URDF link or an extra frame)");
      }
      const int p = m.find_frame(e.parent);
      if (p < 0) fail("extra frame '" + e.name + "': unknown parent frame '" + e.parent + "'");
      if (!e.pose.position.allFinite() || !e.pose.rotation.allFinite() ||
          (e.pose.rotation.transpose() * e.pose.rotation - Matrix3d::Identity()).norm() > 1e-9 ||
          e.pose.rotation.determinant() < 0.0) {
        fail("extra frame '" + e.name + "': pose is not finite or not a rotation");
      }
      Frame f;
      f.name = e.name;
      f.body = m.frames_[static_cast<std::size_t>(p)].body;
      f.placement = m.frames_[static_cast<std::size_t>(p)].placement * e.pose;
      f.parent = p;
      m.frames_.push_back(f);
    }
    auto add_sensors = [&](const std::vector<std::string>& names, SensorType type) {
      for (const std::string& n : names) {
        const int f = m.find_frame(n);
        if (f < 0) fail("unknown sensor frame '" + n + "'");
        m.sensors_.push_back(Sensor{n, type, f});
      }
    };
    add_sensors(opt.force_torque_frames, SensorType::kForceTorque);
    add_sensors(opt.imu_frames, SensorType::kImu);
    return m;
  }
};

namespace {
// urdfdom's links own their children (Link::child_links, shared pointers) and see their parent
// through a weak pointer, so a model is freed only if its links form a tree. Once mcpc has read
// the model (or refused it) the child pointers are dropped: no model urdfdom returns can keep
// itself alive, whatever its joints (XmlScan refuses loops before urdfdom; a loop urdfdom
// rejects itself is freed only if it never forms, which is why that check comes first).
RobotModel load_parsed(const urdf::ModelInterfaceSharedPtr& model, const LoadOptions& options,
                       const UrdfLines& lines) {
  struct ReleaseTree {
    const urdf::ModelInterfaceSharedPtr& model;
    ~ReleaseTree() {
      if (!model) return;
      for (auto& entry : model->links_) {
        if (entry.second) entry.second->child_links.clear();
      }
    }
  } release{model};
  return UrdfLoader::load(model, options, lines);
}

RobotModel load_xml(const std::string& xml, const LoadOptions& options) {
  const UrdfLines lines = check_xml(xml);
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) fail("cannot parse (malformed URDF; urdfdom's message above says where)");
  return load_parsed(model, options, lines);
}
}  // namespace

RobotModel RobotModel::from_urdf_file(const std::string& path, const LoadOptions& options) {
  UrdfLoader::check_options(options);
  // Every error about the file names it: "urdf: robot.urdf: link 'arm' (line 12): ...".
  try {
    return load_xml(read_file(path), options);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const std::string rest = what.rfind("urdf: ", 0) == 0 ? what.substr(6) : what;
    throw std::invalid_argument("urdf: " + path + ": " + rest);
  }
}

RobotModel RobotModel::from_urdf_string(const std::string& xml, const LoadOptions& options) {
  UrdfLoader::check_options(options);
  return load_xml(xml, options);
}
}  // namespace mcpc::robot
