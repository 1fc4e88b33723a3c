// MuJoCo scenes from a motion's contacts (mcpc/mujoco/scene.hpp).
#include "mcpc/mujoco/scene.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "mcpc/config/params.hpp"
#include "mcpc/mujoco/mujoco_robot.hpp"

namespace mcpc::sim {
namespace {

using motion::ContactKind;
using motion::ContactSpec;
using motion::PhaseKind;
using robot::Pose;
using Vector2d = Eigen::Vector2d;
using Polygon = std::vector<Vector2d>;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.10g", std::abs(v) < 1e-15 ? 0.0 : v);
  return buf;
}
std::string vec(const Vector3d& v) { return num(v(0)) + " " + num(v(1)) + " " + num(v(2)); }
std::string quat(const Matrix3d& r) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(r).normalized();
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

/// MuJoCo draws a geom's material only while its rgba is the built-in default; the robot's contact
/// class sets another rgba, so environment geoms restore the default explicitly.
constexpr const char* kUseMaterial = " rgba=\"0.5 0.5 0.5 1\"";

/// Name of the mocap body of a moving contact (the animator finds it by this name).
std::string mocap_name(int limb, int phase) {
  return "mcpc_moving_l" + std::to_string(limb) + "_p" + std::to_string(phase);
}

}  // namespace

std::string grasp_weld_name(int limb, int phase) {
  return "mcpc_grasp_l" + std::to_string(limb) + "_p" + std::to_string(phase);
}

namespace {

/// One unique contact of the motion.
struct Surface {
  const ContactSpec* spec = nullptr;
  int limb = -1;
  int phase = -1;
  bool moving = false;
  bool support = false;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // polygon bounding rectangle, contact frame
  double margin[4] = {0, 0, 0, 0};        // -x, +x, -y, +y
  Polygon footprint;                      // polygon projected on the world xy plane
};

bool same_contact(const ContactSpec& a, const ContactSpec& b) {
  if (a.kind != b.kind || a.num_vertices != b.num_vertices) return false;
  if ((a.pose.position - b.pose.position).norm() > 1e-9) return false;
  if ((a.pose.rotation - b.pose.rotation).norm() > 1e-9) return false;
  for (int k = 0; k < a.num_vertices; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if ((a.vertex_frames[i].position - b.vertex_frames[i].position).norm() > 1e-9) return false;
  }
  return true;
}

/// Same plane: normals within 1 mrad, offsets within 1 mm (motion files round to 0.1 mm).
bool coplanar(const ContactSpec& a, const ContactSpec& b) {
  const Vector3d na = a.pose.rotation.col(2), nb = b.pose.rotation.col(2);
  return na.dot(nb) > std::cos(1e-3) && std::abs(na.dot(b.pose.position - a.pose.position)) < 1e-3;
}

/// Corners of the rectangle [x0 - m0, x1 + m1] x [y0 - m2, y1 + m3] of a contact frame, world.
std::array<Vector3d, 4> corners(const Surface& s, const double* m) {
  const Pose& p = s.spec->pose;
  return {p.act(Vector3d(s.x0 - m[0], s.y0 - m[2], 0.0)),
          p.act(Vector3d(s.x1 + m[1], s.y0 - m[2], 0.0)),
          p.act(Vector3d(s.x1 + m[1], s.y1 + m[3], 0.0)),
          p.act(Vector3d(s.x0 - m[0], s.y1 + m[3], 0.0))};
}

Polygon project(const std::array<Vector3d, 4>& c) {
  Polygon out;
  for (const Vector3d& p : c)
    out.emplace_back(p.x(), p.y());
  return out;
}

/// Strict overlap of two convex polygons (separating axis test; touching is no overlap).
bool overlap(const Polygon& a, const Polygon& b) {
  auto separated_along_edges = [](const Polygon& p, const Polygon& q) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vector2d e = p[(i + 1) % p.size()] - p[i];
      if (e.norm() < 1e-12) continue;
      const Vector2d axis(-e.y(), e.x());
      double p_lo = std::numeric_limits<double>::infinity(), p_hi = -p_lo, q_lo = p_lo,
             q_hi = -p_lo;
      for (const Vector2d& v : p) {
        p_lo = std::min(p_lo, axis.dot(v));
        p_hi = std::max(p_hi, axis.dot(v));
      }
      for (const Vector2d& v : q) {
        q_lo = std::min(q_lo, axis.dot(v));
        q_hi = std::max(q_hi, axis.dot(v));
      }
      const double tol = 1e-9 * axis.norm();
      if (p_hi <= q_lo + tol || q_hi <= p_lo + tol) return true;
    }
    return false;
  };
  return !separated_along_edges(a, b) && !separated_along_edges(b, a);
}

double lowest_z(const std::array<Vector3d, 4>& c) {
  return std::min(std::min(c[0].z(), c[1].z()), std::min(c[2].z(), c[3].z()));
}
double highest_z(const std::array<Vector3d, 4>& c) {
  return std::max(std::max(c[0].z(), c[1].z()), std::max(c[2].z(), c[3].z()));
}

/// How far any point of the support's top face can move from its nominal place [m] (0 static).
double reach(const Surface& s) {
  if (!s.moving) return 0.0;
  double r = 0.0;
  for (const Vector3d& c : corners(s, s.margin))
    r = std::max(r, (c - s.spec->pose.position).norm());
  return s.spec->motion.translation_amplitude.norm() + s.spec->motion.rotation_amplitude.norm() * r;
}

/// SceneOptions::terrain (terrain.hpp): the boards of foothold supports and their rigid motions.
std::vector<SceneTerrainBoard> terrain_boards(const motion::Motion& motion,
                                              const std::vector<Surface>& surfaces,
                                              const TerrainOptions& terrain) {
  const motion::ContactSequence& seq = motion.sequence;
  const std::size_t n = surfaces.size();
  std::vector<Polygon> polygon(n);  // nominal footprints
  for (std::size_t i = 0; i < n; ++i) {
    const ContactSpec& c = *surfaces[i].spec;
    for (int k = 0; k < c.num_vertices; ++k) {
      const Vector3d w = c.pose.act(c.vertex_frames[static_cast<std::size_t>(k)].position);
      polygon[i].emplace_back(w.x(), w.y());
    }
  }
  auto board_surface = [&](std::size_t i) { return surfaces[i].support && !surfaces[i].moving; };
  // Boards: static supports joined when coplanar with overlapping polygons (union-find).
  std::vector<std::size_t> root(n);
  for (std::size_t i = 0; i < n; ++i)
    root[i] = i;
  auto find = [&](std::size_t i) {
    while (root[i] != i)
      i = root[i] = root[root[i]];
    return i;
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      if (board_surface(i) && board_surface(j) && coplanar(*surfaces[i].spec, *surfaces[j].spec) &&
          overlap(polygon[i], polygon[j])) {
        root[find(j)] = find(i);
      }
    }
  }
  // What keeps a board where it is.
  std::vector<char> foot(n, 0), fixed(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!board_surface(i)) continue;
    const std::size_t r = find(i);
    const Surface& s = surfaces[i];
    foot[r] = foot[r] || is_foot(s.limb);
    for (int limb = 0; limb < kMaxLimbs; ++limb) {  // under a contact of the start
      const motion::PhaseInfo p = seq.phase(limb, seq.start_time());
      if (p.kind == PhaseKind::kContact && p.contact && same_contact(*p.contact, *s.spec)) {
        fixed[r] = 1;
      }
    }
    for (std::size_t j = 0; j < n; ++j) {  // stacked over or under another support (rungs)
      if (j != i && surfaces[j].support && !coplanar(*s.spec, *surfaces[j].spec) &&
          overlap(polygon[i], polygon[j])) {
        fixed[r] = 1;
      }
    }
  }
  std::vector<SceneTerrainBoard> boards;
  std::uint64_t draw = 0;
  auto uniform = [&]() {  // SplitMix64 stream of `seed`, in [0, 1)
    const std::uint64_t bits = detail::split_mix(terrain.seed + 0x9E3779B97F4A7C15ULL * draw++);
    return static_cast<double>(bits >> 11) * 0x1.0p-53;
  };
  for (std::size_t r = 0; r < n; ++r) {
    if (!board_surface(r) || find(r) != r || !foot[r] || fixed[r]) continue;
    SceneTerrainBoard b;
    for (std::size_t i = r; i < n; ++i) {
      if (!board_surface(i) || find(i) != r) continue;
      b.contacts.push_back({surfaces[i].limb, surfaces[i].phase});
      b.centre += surfaces[i].spec->nominal_centre();
    }
    b.centre /= static_cast<double>(b.contacts.size());
    b.raise = terrain.height * (2.0 * uniform() - 1.0);
    b.tilt = terrain.tilt_deg * M_PI / 180.0 * (2.0 * uniform() - 1.0);
    const double azimuth = M_PI * uniform();
    b.axis = Vector3d(std::cos(azimuth), std::sin(azimuth), 0.0);
    b.transform.rotation = Eigen::AngleAxisd(b.tilt, b.axis).toRotationMatrix();
    b.transform.position = b.centre + b.raise * Vector3d::UnitZ() - b.transform.rotation * b.centre;
    boards.push_back(std::move(b));
  }
  return boards;
}

std::string read_robot_body(const std::string& path, const std::string& given) {
  std::string text = given;
  if (text.empty()) {
    std::ifstream in(path);
    if (!in) throw std::invalid_argument("SceneOptions.robot_mjcf = '" + path + "' cannot be read");
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  const std::size_t open = text.find("<mujoco");
  const std::size_t open_end = open == std::string::npos ? open : text.find('>', open);
  const std::size_t close = text.rfind("</mujoco>");
  if (open_end == std::string::npos || close == std::string::npos || close < open_end ||
      text[open_end - 1] == '/') {
    throw std::invalid_argument("SceneOptions.robot_mjcf = '" + path +
                                "' has no <mujoco> ... </mujoco> element");
  }
  return text.substr(open_end + 1, close - open_end - 1);
}

/// Appends `extra` to the qpos of every <key> of the robot's keyframes: the free joints of the
/// scene's moving surfaces come after the robot's joints in qpos, and MuJoCo rejects a key of
/// the wrong length.
std::string extend_keyframes(std::string robot, const std::string& extra) {
  if (extra.empty()) return robot;
  std::size_t at = 0;
  while ((at = robot.find("<key", at)) != std::string::npos) {
    const std::size_t end = robot.find('>', at);
    const std::size_t q = robot.find("qpos=\"", at);
    if (end == std::string::npos) break;
    if (q != std::string::npos && q < end) {
      const std::size_t close = robot.find('"', q + 6);
      if (close != std::string::npos && close < end) robot.insert(close, " " + extra);
    }
    at = end;
  }
  return robot;
}

std::string safe_name(const std::string& s) {
  std::string out;
  for (char c : s)
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  return out.empty() ? "motion" : out;
}

}  // namespace

void SceneOptions::validate() const {
  constexpr const char* kOwner = "SceneOptions";
  if (robot_mjcf.empty() && robot_mjcf_text.empty()) {
    param::fail_text(kOwner, "robot_mjcf", "\"\"", "a path when robot_mjcf_text is empty too");
  }
  param::non_negative(kOwner, "support_margin", support_margin, "m");
  param::positive(kOwner, "slab_thickness", slab_thickness, "m");
  param::positive(kOwner, "wall_thickness", wall_thickness, "m");
  param::positive(kOwner, "floor_embed", floor_embed, "m");
  param::non_negative(kOwner, "bar_overhang", bar_overhang, "m");
  param::positive(kOwner, "floor_extent", floor_extent, "m");
  param::non_negative(kOwner, "torsional_friction", torsional_friction, "m");
  param::non_negative(kOwner, "rolling_friction", rolling_friction, "m");
  param::in_open_closed(kOwner, "up_normal_cos", up_normal_cos, 0.0, 1.0);
  // (time constant [s], damping ratio [-]): no unit in the message.
  param::all_positive(kOwner, "grasp_solref", grasp_solref);
  param::positive(kOwner, "moving_mass", moving_mass, "kg");
  param::all_positive(kOwner, "moving_solref", moving_solref);
  param::int_in(kOwner, "env_group", env_group, 0, 5);
  terrain.validate();
}

void TerrainOptions::validate(const std::string& owner) const {
  param::in_closed(owner.c_str(), "height", height, 0.0, kMaxHeight, "m");
  param::in_closed(owner.c_str(), "tilt_deg", tilt_deg, 0.0, kMaxTiltDeg, "deg");
}

motion::ContactSpec SceneTerrainBoard::apply(const motion::ContactSpec& nominal) const {
  motion::ContactSpec c = nominal;
  c.pose = transform * nominal.pose;
  return c;
}

Scene make_scene(const motion::Motion& motion, const SceneOptions& options) {
  options.validate();
  const std::string robot = read_robot_body(options.robot_mjcf, options.robot_mjcf_text);
  const motion::ContactSequence& seq = motion.sequence;

  // Unique contacts (static ones deduplicated by pose and polygon; moving ones per phase).
  std::vector<Surface> surfaces;
  for (int limb = 0; limb < kMaxLimbs; ++limb) {
    const auto& phases = seq.phases(limb);
    for (std::size_t p = 0; p < phases.size(); ++p) {
      if (phases[p].kind != PhaseKind::kContact) continue;
      const ContactSpec& c = phases[p].contact;
      const bool moving = !c.motion.is_static();
      bool duplicate = false;
      for (const Surface& s : surfaces) {
        duplicate = duplicate || (!moving && !s.moving && same_contact(*s.spec, c));
      }
      if (duplicate) continue;
      Surface s;
      s.spec = &c;
      s.limb = limb;
      s.phase = static_cast<int>(p);
      s.moving = moving;
      s.support = c.kind == ContactKind::kSurface && c.pose.rotation(2, 2) >= options.up_normal_cos;
      s.x0 = s.y0 = std::numeric_limits<double>::infinity();
      s.x1 = s.y1 = -s.x0;
      for (int k = 0; k < c.num_vertices; ++k) {
        const Vector3d& v = c.vertex_frames[static_cast<std::size_t>(k)].position;
        s.x0 = std::min(s.x0, v.x());
        s.x1 = std::max(s.x1, v.x());
        s.y0 = std::min(s.y0, v.y());
        s.y1 = std::max(s.y1, v.y());
      }
      surfaces.push_back(s);
    }
  }

  // Uneven floors: the foothold supports moved, board by board; from here on every rule below
  // sees the moved contacts (margins, slabs, floor), the motion keeps the nominal ones.
  std::vector<SceneTerrainBoard> boards;
  std::deque<ContactSpec> moved;  // stable addresses for Surface::spec
  if (options.terrain.enabled()) {
    boards = terrain_boards(motion, surfaces, options.terrain);
    for (const SceneTerrainBoard& b : boards) {
      for (const std::array<int, 2>& lp : b.contacts) {
        for (Surface& s : surfaces) {
          if (s.limb != lp[0] || s.phase != lp[1]) continue;
          moved.push_back(b.apply(*s.spec));
          s.spec = &moved.back();
        }
      }
    }
  }
  for (Surface& s : surfaces) {
    for (int k = 0; k < s.spec->num_vertices; ++k) {
      const Vector3d w =
          s.spec->pose.act(s.spec->vertex_frames[static_cast<std::size_t>(k)].position);
      s.footprint.emplace_back(w.x(), w.y());
    }
  }

  // Support margins: grow each side (-x, +x, -y, +y in turn) up to support_margin while the top
  // face's xy projection stays clear of every support polygon on another plane that it does not
  // already cover with zero margin (those are stacked: handled by the slab rule below).
  const double zero[4] = {0, 0, 0, 0};
  for (Surface& s : surfaces) {
    if (s.spec->kind != ContactKind::kSurface) continue;
    for (double& m : s.margin)
      m = 0.0;
    if (!s.support) {
      for (double& m : s.margin)
        m = options.support_margin;
      continue;
    }
    std::vector<const Surface*> neighbours;
    bool stacked = false;
    for (const Surface& o : surfaces) {
      if (&o == &s || !o.support || coplanar(*s.spec, *o.spec)) continue;
      if (overlap(project(corners(s, zero)), o.footprint)) {
        stacked = true;
        continue;
      }
      neighbours.push_back(&o);
    }
    // A support above or below another one (ladder rungs) is the contact polygon itself: a
    // margin would make a rung deeper than the motion says (Fig. 4C: 75 mm, not 155 mm), and a
    // foot rising from one rung to the next must clear it.
    if (stacked) continue;
    auto clear = [&](const double* m) {
      const Polygon top = project(corners(s, m));
      for (const Surface* o : neighbours) {
        if (overlap(top, o->footprint)) return false;
      }
      return true;
    };
    for (int side = 0; side < 4; ++side) {
      s.margin[side] = options.support_margin;
      if (clear(s.margin)) continue;
      double lo = 0.0, hi = options.support_margin;
      for (int it = 0; it < 40; ++it) {
        s.margin[side] = 0.5 * (lo + hi);
        (clear(s.margin) ? lo : hi) = s.margin[side];
      }
      s.margin[side] = lo;
    }
  }

  // Floor: the lowest point of the foot supports' top faces (of any support if no foot has one).
  double floor_z = std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 2 && !std::isfinite(floor_z); ++pass) {
    for (const Surface& s : surfaces) {
      if (s.support && (pass == 1 || is_foot(s.limb))) {
        floor_z = std::min(floor_z, lowest_z(corners(s, s.margin)) - reach(s));
      }
    }
  }
  if (!std::isfinite(floor_z)) floor_z = 0.0;

  // Extent of everything (floor size, camera).
  Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Surface& s : surfaces) {
    lo = lo.cwiseMin(s.spec->pose.position);
    hi = hi.cwiseMax(s.spec->pose.position);
  }
  if (surfaces.empty()) lo = hi = Vector3d(0.0, 0.0, floor_z);
  const Vector3d centre = 0.5 * (lo + hi);

  Scene scene;
  scene.floor_height = floor_z;
  scene.terrain = std::move(boards);
  std::ostringstream env;
  auto env_attributes = [&](const ContactSpec& c) {
    std::string a;
    if (!options.contact_class.empty()) a += " class=\"" + options.contact_class + "\"";
    a += " group=\"" + std::to_string(options.env_group) + "\" contype=\"2\" conaffinity=\"1\"";
    a += " priority=\"1\" friction=\"" + num(c.friction) + " " + num(options.torsional_friction) +
         " " + num(options.rolling_friction) + "\"";
    return a;
  };

  int counter = 0;
  std::ostringstream mocap, moving_welds, moving_qpos;
  for (const Surface& s : surfaces) {
    const ContactSpec& c = *s.spec;
    SceneElement e;
    e.limb = s.limb;
    e.phase = s.phase;
    e.moving = s.moving;
    // Geometry in the contact frame; static geoms get world poses, moving ones live in a mocap
    // body whose frame is the contact frame.
    Vector3d local_pos;
    Vector3d half;
    std::string type = "box", material = "mcpc_support";
    std::string fromto;
    if (c.kind == ContactKind::kGrasp) {
      e.kind = SceneElement::Kind::kBar;
      double radius = 0.0;
      for (int k = 0; k < c.num_vertices; ++k) {
        const Vector3d& v = c.vertex_frames[static_cast<std::size_t>(k)].position;
        radius += std::hypot(v.x(), v.z()) / c.num_vertices;
      }
      const Vector3d a(0.0, s.y0 - options.bar_overhang, 0.0),
          b(0.0, s.y1 + options.bar_overhang, 0.0);
      type = "capsule";
      material = "mcpc_bar";
      half = Vector3d(radius, 0.0, 0.0);
      fromto = s.moving ? vec(a) + " " + vec(b) : vec(c.pose.act(a)) + " " + vec(c.pose.act(b));
    } else {
      std::copy(s.margin, s.margin + 4, e.margin);
      const double hx = 0.5 * (s.x1 + s.margin[1] - s.x0 + s.margin[0]);
      const double hy = 0.5 * (s.y1 + s.margin[3] - s.y0 + s.margin[2]);
      const double cx = 0.5 * (s.x1 + s.margin[1] + s.x0 - s.margin[0]);
      const double cy = 0.5 * (s.y1 + s.margin[3] + s.y0 - s.margin[2]);
      double thickness = options.wall_thickness;
      e.kind = SceneElement::Kind::kPlate;
      if (s.support) {
        const auto top = corners(s, s.margin);
        // Lower supports on another plane under this one make it a slab.
        double gap = std::numeric_limits<double>::infinity();
        const Polygon footprint = project(top);
        for (const Surface& o : surfaces) {
          if (&o == &s || !o.support || coplanar(c, *o.spec)) continue;
          const auto other = corners(o, zero);
          if (highest_z(other) < lowest_z(top) && overlap(footprint, o.footprint)) {
            gap = std::min(gap, lowest_z(top) - highest_z(other));
          }
        }
        if (std::isfinite(gap)) {
          e.kind = SceneElement::Kind::kSlab;
          thickness = std::min(options.slab_thickness, 0.5 * gap);
        } else {
          e.kind = SceneElement::Kind::kSupport;
          // Every bottom corner floor_embed below the floor, wherever a moving support goes.
          thickness = (highest_z(top) - floor_z + options.floor_embed + 2.0 * reach(s)) /
                      c.pose.rotation(2, 2);
        }
      }
      local_pos = Vector3d(cx, cy, -0.5 * thickness);
      half = Vector3d(hx, hy, 0.5 * thickness);
      if (e.kind == SceneElement::Kind::kPlate) material = "mcpc_wall";
    }
    const char* prefix = e.kind == SceneElement::Kind::kBar     ? "bar"
                         : e.kind == SceneElement::Kind::kPlate ? "plate"
                         : e.kind == SceneElement::Kind::kSlab  ? "slab"
                                                                : "support";
    e.name = "mcpc_" + std::string(prefix) + "_" + std::to_string(counter++);
    std::ostringstream geom;
    geom << "<geom name=\"" << e.name << "\" type=\"" << type << "\"";
    if (type == "capsule") {
      geom << " fromto=\"" << fromto << "\" size=\"" << num(half.x()) << "\"";
    } else if (s.moving) {
      geom << " pos=\"" << vec(local_pos) << "\" size=\"" << vec(half) << "\"";
    } else {
      geom << " pos=\"" << vec(c.pose.act(local_pos)) << "\" quat=\"" << quat(c.pose.rotation)
           << "\" size=\"" << vec(half) << "\"";
    }
    geom << " material=\"" << material << "\"" << env_attributes(c) << kUseMaterial << "/>";
    if (s.moving) {
      // A mocap body has no velocity, so MuJoCo's friction would not carry a foot along with
      // it. The surface is therefore a dynamic body (free joint, heavy) welded stiffly to the
      // mocap target that SceneAnimator moves: it has the target's velocity, and friction acts.
      const std::string target = mocap_name(s.limb, s.phase);
      mocap << "    <body name=\"" << target << "\" mocap=\"true\" pos=\"" << vec(c.pose.position)
            << "\" quat=\"" << quat(c.pose.rotation) << "\"/>\n"
            << "    <body name=\"" << target << "_body\" pos=\"" << vec(c.pose.position)
            << "\" quat=\"" << quat(c.pose.rotation) << "\">\n      <freejoint name=\"" << target
            << "_joint\"/>\n      <inertial pos=\"0 0 0\" mass=\"" << num(options.moving_mass)
            << "\" diaginertia=\"" << num(options.moving_mass) << " " << num(options.moving_mass)
            << " " << num(options.moving_mass) << "\"/>\n      " << geom.str() << "\n    </body>\n";
      const Eigen::Quaterniond q0 = Eigen::Quaterniond(c.pose.rotation).normalized();
      moving_qpos << (moving_qpos.tellp() > 0 ? " " : "") << vec(c.pose.position) << " "
                  << num(q0.w()) << " " << num(q0.x()) << " " << num(q0.y()) << " " << num(q0.z());
      moving_welds << "    <weld name=\"" << target << "_weld\" body1=\"" << target
                   << "_body\" body2=\"" << target << "\" solref=\""
                   << num(options.moving_solref[0]) << " " << num(options.moving_solref[1])
                   << "\"/>\n";
    } else {
      env << "    " << geom.str() << "\n";
    }
    scene.elements.push_back(e);
  }

  // Floor: the friction of the lowest foot contact (of the first contact if none).
  const ContactSpec* floor_contact = surfaces.empty() ? nullptr : surfaces.front().spec;
  double best = std::numeric_limits<double>::infinity();
  for (const Surface& s : surfaces) {
    if (s.support && is_foot(s.limb) && s.spec->pose.position.z() < best) {
      best = s.spec->pose.position.z();
      floor_contact = s.spec;
    }
  }
  ContactSpec default_floor;
  const ContactSpec& fc = floor_contact ? *floor_contact : default_floor;
  const Vector3d half_extent = 0.5 * (hi - lo) + Vector3d::Constant(options.floor_extent);
  SceneElement floor;
  floor.kind = SceneElement::Kind::kFloor;
  floor.name = "mcpc_floor";
  scene.elements.insert(scene.elements.begin(), floor);

  // Camera: from the front left, above, looking at the middle of the motion at CoM height.
  const Vector3d target(centre.x(), centre.y(), floor_z + 0.5 * (hi.z() - floor_z) + 0.8);
  const double distance = std::max(3.5, 1.5 * (hi - lo).head<2>().norm() + 2.0);
  const Vector3d eye = target + distance * Vector3d(0.35, -0.9, 0.3).normalized();
  const Vector3d forward = (target - eye).normalized();
  const Vector3d right = forward.cross(Vector3d::UnitZ()).normalized();
  const Vector3d up = right.cross(forward);

  // Grasps: one weld per grasp phase of a limb with a grasp body, inactive until the simulation
  // engages it (GraspManager), body2 = the bar's mocap body for a moving bar, else the world.
  std::ostringstream welds;
  for (int limb = 0; limb < kNumStandardLimbs; ++limb) {
    const std::string& hand = options.grasp_bodies[static_cast<std::size_t>(limb)];
    if (hand.empty()) continue;
    const auto& phases = seq.phases(limb);
    for (std::size_t p = 0; p < phases.size(); ++p) {
      if (phases[p].kind != PhaseKind::kContact || phases[p].contact.kind != ContactKind::kGrasp) {
        continue;
      }
      std::string body2;
      if (!phases[p].contact.motion.is_static()) {
        for (const Surface& s : surfaces) {
          if (s.spec == &phases[p].contact) body2 = mocap_name(s.limb, s.phase) + "_body";
        }
      }
      const std::string name = grasp_weld_name(limb, static_cast<int>(p));
      const std::string attributes = " body1=\"" + hand + "\"" +
                                     (body2.empty() ? "" : " body2=\"" + body2 + "\"") +
                                     " active=\"false\" solref=\"" + num(options.grasp_solref[0]) +
                                     " " + num(options.grasp_solref[1]) + "\"";
      if (options.grasp_hinge) {  // anchors set when the grasp engages (MujocoRobot)
        welds << "    <connect name=\"" << name << "\"" << attributes << " anchor=\"0 0 0\"/>\n"
              << "    <connect name=\"" << name << kGraspHingeSuffix << "\"" << attributes
              << " anchor=\"0 0 0\"/>\n";
      } else {
        welds << "    <weld name=\"" << name << "\"" << attributes << "/>\n";
      }
      scene.grasp_welds.push_back(
          {limb, static_cast<int>(p), grasp_weld_name(limb, static_cast<int>(p))});
    }
  }
  welds << moving_welds.str();
  const std::string equality =
      welds.str().empty() ? std::string() : "  <equality>\n" + welds.str() + "  </equality>\n";

  std::ostringstream out;
  out << "<mujoco model=\"mcpc_scene_" << safe_name(motion.name) << "\">\n"
      << "  <!-- Generated by mcpc::sim::make_scene_xml from the motion's contacts; robot from "
      << safe_name(options.robot_mjcf.substr(options.robot_mjcf.find_last_of('/') + 1)) << " -->\n"
      << extend_keyframes(robot, moving_qpos.str()) << "\n"
      << "  <visual>\n    <global offwidth=\"1920\" offheight=\"1080\"/>\n"
      << "    <quality shadowsize=\"4096\"/>\n  </visual>\n"
      << "  <asset>\n"
      << "    <texture name=\"mcpc_sky\" type=\"skybox\" builtin=\"gradient\" width=\"256\" "
         "height=\"256\" rgb1=\"0.55 0.7 0.85\" rgb2=\"0.15 0.2 0.3\"/>\n"
      << "    <texture name=\"mcpc_grid\" type=\"2d\" builtin=\"checker\" width=\"512\" "
         "height=\"512\" rgb1=\"0.35 0.38 0.42\" rgb2=\"0.45 0.48 0.52\"/>\n"
      << "    <material name=\"mcpc_floor\" texture=\"mcpc_grid\" texrepeat=\"1 1\" "
         "texuniform=\"true\"/>\n"
      << "    <material name=\"mcpc_support\" rgba=\"0.62 0.55 0.45 1\"/>\n"
      << "    <material name=\"mcpc_wall\" rgba=\"0.55 0.6 0.5 0.8\"/>\n"
      << "    <material name=\"mcpc_bar\" rgba=\"0.8 0.6 0.2 1\"/>\n"
      << "  </asset>\n"
      << "  <worldbody>\n"
      << "    <light name=\"mcpc_sun\" directional=\"true\" castshadow=\"true\" pos=\""
      << vec(Vector3d(centre.x(), centre.y(), floor_z + 6.0)) << "\" dir=\"0.2 0.3 -1\"/>\n"
      << "    <camera name=\"mcpc_overview\" pos=\"" << vec(eye) << "\" xyaxes=\"" << vec(right)
      << " " << vec(up) << "\"/>\n"
      << "    <geom name=\"mcpc_floor\" type=\"plane\" pos=\""
      << vec(Vector3d(centre.x(), centre.y(), floor_z)) << "\" size=\"" << num(half_extent.x())
      << " " << num(half_extent.y()) << " 0.1\" material=\"mcpc_floor\"" << env_attributes(fc)
      << kUseMaterial << "/>\n"
      << env.str() << mocap.str() << "  </worldbody>\n"
      << equality << "</mujoco>\n";
  scene.xml = out.str();
  return scene;
}

std::string make_scene_xml(const motion::Motion& motion, const SceneOptions& options) {
  return make_scene(motion, options).xml;
}

SceneAnimator::SceneAnimator(const motion::Motion& motion, const mjModel* m) {
  for (int limb = 0; limb < kMaxLimbs; ++limb) {
    const auto& phases = motion.sequence.phases(limb);
    for (std::size_t p = 0; p < phases.size(); ++p) {
      if (phases[p].kind != PhaseKind::kContact || phases[p].contact.motion.is_static()) continue;
      const std::string name = mocap_name(limb, static_cast<int>(p));
      const int body = mj_name2id(m, mjOBJ_BODY, name.c_str());
      if (body < 0 || m->body_mocapid[body] < 0) {
        throw std::invalid_argument("SceneAnimator: no mocap body '" + name + "' for the moving " +
                                    "contact of limb " + limb_name(limb) + ", phase " +
                                    std::to_string(p));
      }
      const int dynamic = mj_name2id(m, mjOBJ_BODY, (name + "_body").c_str());
      int qpos = -1, qvel = -1;
      if (dynamic >= 0 && m->body_jntnum[dynamic] == 1 &&
          m->jnt_type[m->body_jntadr[dynamic]] == mjJNT_FREE) {
        qpos = m->jnt_qposadr[m->body_jntadr[dynamic]];
        qvel = m->jnt_dofadr[m->body_jntadr[dynamic]];
      }
      bodies_.push_back(Moving{&phases[p].contact, m->body_mocapid[body], qpos, qvel});
    }
  }
}

void SceneAnimator::apply(mjData* d, double t) const noexcept {
  for (const Moving& b : bodies_) {
    const Pose pose = b.contact->pose_at(t);
    const Eigen::Quaterniond q = Eigen::Quaterniond(pose.rotation).normalized();
    for (int k = 0; k < 3; ++k)
      d->mocap_pos[3 * b.mocap + k] = pose.position(k);
    d->mocap_quat[4 * b.mocap + 0] = q.w();
    d->mocap_quat[4 * b.mocap + 1] = q.x();
    d->mocap_quat[4 * b.mocap + 2] = q.y();
    d->mocap_quat[4 * b.mocap + 3] = q.z();
  }
}

void SceneAnimator::place(mjData* d, double t, bool with_velocity) const noexcept {
  apply(d, t);
  for (const Moving& b : bodies_) {
    if (b.qpos < 0) continue;
    const Pose pose = b.contact->pose_at(t);
    const Vector6d v = with_velocity ? b.contact->velocity_at(t) : Vector6d::Zero();
    const Eigen::Quaterniond q = Eigen::Quaterniond(pose.rotation).normalized();
    for (int k = 0; k < 3; ++k) {
      d->qpos[b.qpos + k] = pose.position(k);
      d->qvel[b.qvel + k] = v(k);
      d->qvel[b.qvel + 3 + k] = (pose.rotation.transpose() * v.tail<3>())(k);  // local angular
    }
    d->qpos[b.qpos + 3] = q.w();
    d->qpos[b.qpos + 4] = q.x();
    d->qpos[b.qpos + 5] = q.y();
    d->qpos[b.qpos + 6] = q.z();
  }
}

void SceneAnimator::hook(const mjModel*, mjData* d, void* animator) {
  const SceneAnimator* a = static_cast<const SceneAnimator*>(animator);
  a->apply(d, std::max(d->time + a->clock_offset_, a->start_time_));
}

}  // namespace mcpc::sim
