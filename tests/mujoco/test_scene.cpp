// Scenes generated from motions: they load, every contact of the motion lies on a generated
// surface (rays), supports stop short of neighbouring contacts at other heights, the environment
// takes the motion's friction and the model's contact parameters, moving contacts move, and the
// humanoid stands on a generated floor.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "mcpc/mujoco/scene.hpp"
#include "mujoco_test_util.hpp"

namespace mcpc::sim {
namespace {

using motion::ContactKind;
using motion::ContactSpec;
using motion::PhaseKind;

SceneOptions options() {
  SceneOptions o;
  o.robot_mjcf = test::model_dir() + "/mcpc_humanoid_robot.xml";
  return o;
}

MujocoRobotParams scene_params(const Scene& scene) {
  MujocoRobotParams p = test::humanoid_params();
  p.scene_path.clear();
  p.scene_xml = scene.xml;
  p.asset_dir = test::model_dir();
  return p;
}

/// A loaded scene with mj_ray restricted to the environment's geom group.
class LoadedScene {
 public:
  LoadedScene(const motion::Motion& motion, const SceneOptions& o = options())
      : scene_(make_scene(motion, o)), robot_(scene_params(scene_)) {
    group_[o.env_group] = 1;
  }
  /// Distance along `dir` to the first environment geom from `from` (-1 if none); geom id.
  double ray(const Vector3d& from, const Vector3d& dir, int* geom = nullptr) const {
    int id = -1;
    const double dist =
        mj_ray(robot_.model(), robot_.data(), from.data(), dir.data(), group_, 1, -1, &id);
    if (geom) *geom = id;
    return dist;
  }
  /// Height [m] where a vertical ray from 2 m above (x, y) first meets the environment
  /// (-inf when it meets nothing).
  double height_at(double x, double y) const {
    const double top = 1e3;
    const double d = ray(Vector3d(x, y, top), Vector3d(0.0, 0.0, -1.0));
    return d < 0.0 ? -std::numeric_limits<double>::infinity() : top - d;
  }
  const Scene& scene() const { return scene_; }
  const MujocoRobot& robot() const { return robot_; }

 private:
  Scene scene_;
  MujocoRobot robot_;
  mjtByte group_[mjNGROUP] = {0, 0, 0, 0, 0, 0};
};

std::vector<const ContactSpec*> contacts_of(const motion::Motion& motion, bool feet_only) {
  std::vector<const ContactSpec*> out;
  for (int limb = 0; limb < kMaxLimbs; ++limb) {
    if (feet_only && !is_foot(limb)) continue;
    for (const motion::LimbPhase& p : motion.sequence.phases(limb)) {
      if (p.kind == PhaseKind::kContact) out.push_back(&p.contact);
    }
  }
  return out;
}

/// Outward normal of the face of box or plane `geom` that contains the world point p.
Vector3d face_normal(const mjModel* m, const mjData* d, int geom, const Vector3d& p) {
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> r(d->geom_xmat + 9 * geom);
  if (m->geom_type[geom] == mjGEOM_PLANE) return r.col(2);
  EXPECT_EQ(m->geom_type[geom], mjGEOM_BOX);
  const Vector3d local = r.transpose() * (p - Vector3d(d->geom_xpos + 3 * geom));
  int face = 0;
  double best = -1.0;
  for (int k = 0; k < 3; ++k) {
    const double q = std::abs(local(k)) / m->geom_size[3 * geom + k];
    if (q > best) best = q, face = k;
  }
  return (local(face) > 0.0 ? 1.0 : -1.0) * r.col(face);
}

/// A vertical ray at a foot contact's centre meets the contact plane: height within 1 mm, the
/// normal of the face hit = the contact normal.
void expect_support_under(const LoadedScene& s, const ContactSpec& c, const std::string& what) {
  const Vector3d centre = c.nominal_centre();
  const Vector3d n = c.pose.rotation.col(2);
  const Vector3d from(centre.x(), centre.y(), centre.z() + 1.0);
  int geom = -1;
  const double d = s.ray(from, Vector3d(0.0, 0.0, -1.0), &geom);
  ASSERT_GE(geom, 0) << what;
  const Vector3d hit = from - d * Vector3d::UnitZ();
  EXPECT_NEAR(hit.z(), centre.z(), 1e-3) << what;
  const Vector3d normal = face_normal(s.robot().model(), s.robot().data(), geom, hit);
  EXPECT_GT(normal.dot(n), std::cos(1e-6))
      << what << ": normal " << normal.transpose() << ", contact " << n.transpose();
}

motion::Motion load(const std::string& name) {
  return motion::load_motion_file(test::motion_path(name));
}

TEST(Scene, WalkFlatStairsAndRampContactsLieOnTheEnvironment) {
  for (const char* name : {"walk_flat", "walk_stairs", "walk_ramp"}) {
    const motion::Motion motion = load(name);
    const LoadedScene s(motion);
    for (const ContactSpec* c : contacts_of(motion, true))
      expect_support_under(s, *c, name);
  }
}

TEST(Scene, FloorIsAtTheLowestFootContact) {
  EXPECT_NEAR(make_scene(load("walk_flat"), options()).floor_height, 0.0, 1e-12);
  EXPECT_NEAR(make_scene(load("walk_stairs"), options()).floor_height, 0.0, 1e-12);
  // The ramp's first contact is tilted 10 deg about its centre at z = 0: the floor meets the
  // lowest corner of its support, (0.12 + margin) sin 10 deg below.
  const Scene ramp = make_scene(load("walk_ramp"), options());
  EXPECT_NEAR(ramp.floor_height, -(0.12 + options().support_margin) * std::sin(10.0 * M_PI / 180.0),
              1e-6);
  // Away from every support a ray meets the floor.
  const LoadedScene s(load("walk_stairs"));
  EXPECT_NEAR(s.height_at(-1.5, 1.0), 0.0, 1e-9);
}

TEST(Scene, StairsAreNotReachedAt20CmOutsideTheSupports) {
  const motion::Motion motion = load("walk_stairs");
  const LoadedScene s(motion);
  const SceneOptions o = options();
  int checked = 0;
  for (const ContactSpec* c : contacts_of(motion, true)) {
    if (c->pose.position.z() < 0.05) continue;  // the steps, not the floor
    // Half sizes of the sole polygon; 0.2 m beyond the support's edge (polygon + margin) ahead,
    // behind and on the outer side (away from the other foot on the same step).
    const double hx = 0.12 + o.support_margin + 0.2, hy = 0.07 + o.support_margin + 0.2;
    const double outer = c->pose.position.y() > 0.0 ? 1.0 : -1.0;
    for (const Vector3d& offset :
         {Vector3d(hx, 0, 0), Vector3d(-hx, 0, 0), Vector3d(0, outer * hy, 0)}) {
      const Vector3d p = c->nominal_centre() + offset;
      EXPECT_GT(std::abs(s.height_at(p.x(), p.y()) - c->pose.position.z()), 0.1)
          << "at " << p.transpose();
      ++checked;
    }
  }
  EXPECT_EQ(checked, 18);
}

// A motion 50 m / -20 m from the origin, its floor 3 m up: a step up and a tilted contact.
const char* kFarMotion = R"(
name: far_away
defaults: {mu: 0.5, margin: 0.01, size: [0.24, 0.14]}
contacts:
  lf0: {position: [50, -19.9, 3]}
  rf0: {position: [50, -20.1, 3]}
  lf1: {position: [50.35, -19.9, 3.15]}
  rf1: {position: [50.35, -20.1, 3.15]}
  rf2: {position: [50.8, -20.1, 3.2], rpy_deg: [0, -8, 0]}
limbs:
  left_foot:
    - {start: 0, end: 1, contact: lf0}
    - {start: 1, end: 1.7, swing: true}
    - {start: 1.7, end: 5, contact: lf1}
  right_foot:
    - {start: 0, end: 2, contact: rf0}
    - {start: 2, end: 2.7, swing: true}
    - {start: 2.7, end: 3.5, contact: rf1}
    - {start: 3.5, end: 4.2, swing: true}
    - {start: 4.2, end: 5, contact: rf2}
)";

TEST(Scene, MotionFarFromTheOriginGetsItsOwnFloorAndSupports) {
  const motion::Motion motion = motion::load_motion_string(kFarMotion, "far_away");
  const LoadedScene s(motion);
  EXPECT_NEAR(s.scene().floor_height, 3.0, 1e-12);
  for (const ContactSpec* c : contacts_of(motion, true))
    expect_support_under(s, *c, "far_away");
  EXPECT_NEAR(s.height_at(48.0, -21.0), 3.0, 1e-9);  // floor around the motion
  EXPECT_NEAR(s.height_at(52.5, -18.0), 3.0, 1e-9);
  // The floor has the motion's friction (the lowest foot contact's mu = 0.5).
  const mjModel* m = s.robot().model();
  const int floor = mj_name2id(m, mjOBJ_GEOM, "mcpc_floor");
  ASSERT_GE(floor, 0);
  EXPECT_EQ(m->geom_friction[3 * floor], 0.5);
}

TEST(Scene, EveryContactOfEveryExampleLiesOnTheEnvironment) {
  // Surface contacts: a ray along -n from 3 cm above the contact centre meets the contact plane.
  // Grasps: a bar of the grasp radius along the contact frame's y axis.
  for (const char* name :
       {"walk_flat", "walk_stairs", "walk_ramp", "scaffold_wall", "handrail_stairs", "ladder",
        "hands_support_swing", "moving_floors", "cartwheel"}) {
    const motion::Motion motion = load(name);
    const LoadedScene s(motion);
    const mjModel* m = s.robot().model();
    for (const ContactSpec* c : contacts_of(motion, false)) {
      const Vector3d n = c->pose.rotation.col(2);
      if (c->kind == ContactKind::kSurface) {
        int geom = -1;
        const double d = s.ray(c->nominal_centre() + 0.03 * n, -n, &geom);
        EXPECT_NEAR(d, 0.03, 1e-3) << name << " at " << c->nominal_centre().transpose();
      } else {
        // From 0.1 m beside the bar axis toward it (along the frame's x): the bar surface at
        // the grasp radius.
        const Vector3d side = c->pose.rotation.col(0);
        int geom = -1;
        const double d = s.ray(c->pose.position + 0.1 * side, -side, &geom);
        ASSERT_GE(geom, 0) << name;
        EXPECT_EQ(m->geom_type[geom], mjGEOM_CAPSULE) << name;
        EXPECT_NEAR(d, 0.1 - m->geom_size[3 * geom], 1e-6) << name;
        const Vector3d& v = c->vertex_frames[0].position;  // on the bar surface, bar along y
        EXPECT_NEAR(m->geom_size[3 * geom], std::hypot(v.x(), v.z()), 1e-9) << name;
      }
    }
  }
}

TEST(Scene, SupportsStopAtANeighbouringFootprintAtAnotherHeight) {
  // Two steps 3 cm apart (less than the 4 cm margin): the upper support must not cover the lower
  // sole, nor the lower one the upper sole.
  const char* yaml = R"(
name: tight_steps
defaults: {size: [0.24, 0.14]}
contacts:
  a: {position: [0, 0.1, 0]}
  b: {position: [0.27, 0.1, 0.12]}
  c: {position: [0, -0.1, 0]}
limbs:
  left_foot:
    - {start: 0, end: 1, contact: a}
    - {start: 1, end: 1.5, swing: true}
    - {start: 1.5, end: 3, contact: b}
  right_foot:
    - {start: 0, end: 3, contact: c}
)";
  const motion::Motion motion = motion::load_motion_string(yaml);
  const LoadedScene s(motion);
  // Lower sole x in [-0.12, 0.12], upper sole in [0.15, 0.39].
  EXPECT_NEAR(s.height_at(0.119, 0.1), 0.0, 1e-9);
  EXPECT_NEAR(s.height_at(0.151, 0.1), 0.12, 1e-9);
  EXPECT_NEAR(s.height_at(0.3, 0.1 + 0.07 + 0.039), 0.12, 1e-9);  // full margin sideways
  EXPECT_NEAR(s.height_at(0.3, 0.1 + 0.07 + 0.041), 0.0, 1e-9);
  for (const SceneElement& e : s.scene().elements) {
    if (e.kind != SceneElement::Kind::kSupport || e.limb != 0) continue;
    if (e.phase == 0) {
      EXPECT_NEAR(e.margin[1], 0.03, 1e-9);  // +x of the lower support
    } else {
      EXPECT_NEAR(e.margin[0], 0.03, 1e-9);  // -x of the upper support
    }
    EXPECT_NEAR(e.margin[2], options().support_margin, 1e-12);
  }
}

TEST(Scene, LadderRungsAreSlabs) {
  const motion::Motion motion = load("ladder");
  const Scene scene = make_scene(motion, options());
  int slabs = 0, supports = 0, bars = 0;
  for (const SceneElement& e : scene.elements) {
    slabs += e.kind == SceneElement::Kind::kSlab;
    supports += e.kind == SceneElement::Kind::kSupport;
    bars += e.kind == SceneElement::Kind::kBar;
  }
  // Rungs at 0.2 m hold up to the floor; the 0.4 m rungs sit above them, so they are slabs.
  EXPECT_EQ(slabs, 2);
  EXPECT_EQ(supports, 4);  // two floor contacts, two 0.2 m rungs
  EXPECT_EQ(bars, 6);
  const LoadedScene s(motion);
  // The upper rung's top, from below the grasped rungs (1.2 m and up).
  EXPECT_NEAR(s.ray(Vector3d(0.3, 0.15, 0.6), Vector3d(0, 0, -1)), 0.2, 1e-9);
  // The upper rung is a slab of slab_thickness (the gap to the lower rung is 0.2 m); below it,
  // the lower rung's top at 0.2 m.
  EXPECT_NEAR(s.ray(Vector3d(0.3, 0.15, 0.25), Vector3d(0, 0, 1)), 0.1, 1e-9);
  EXPECT_NEAR(s.ray(Vector3d(0.3, 0.15, 0.34), Vector3d(0, 0, -1)), 0.14, 1e-9);
  // Stacked rungs take no margin: they are as deep as the toe contacts, 75 mm (Fig. 4C), not
  // 75 mm + 2 x support_margin. 3 mm inside the front and back edges a ray meets the rung at
  // 0.4 m, 3 mm outside it falls to the floor.
  for (const double sign : {-1.0, 1.0}) {
    const double edge = 0.3 + sign * 0.0375;
    EXPECT_NEAR(s.ray(Vector3d(edge - sign * 0.003, 0.15, 0.6), Vector3d(0, 0, -1)), 0.2, 1e-9);
    EXPECT_NEAR(s.ray(Vector3d(edge + sign * 0.003, 0.15, 0.6), Vector3d(0, 0, -1)), 0.6, 1e-9);
  }
  for (const SceneElement& e : scene.elements) {
    if (e.kind != SceneElement::Kind::kSlab &&
        (e.kind != SceneElement::Kind::kSupport || e.limb < 0 || e.phase == 0)) {
      continue;  // the rungs: slabs and the supports of the later foot phases
    }
    for (const double m : e.margin)
      EXPECT_EQ(m, 0.0) << e.name;
  }
}

TEST(Scene, EnvironmentTakesTheMotionFrictionAndTheModelContactParameters) {
  const LoadedScene s(load("walk_stairs"));
  const mjModel* m = s.robot().model();
  const int sole = mj_name2id(m, mjOBJ_GEOM, "l_sole_geom");
  EXPECT_EQ(m->opt.cone, mjCONE_ELLIPTIC);
  int env = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] != 0) continue;  // robot geoms
    ++env;
    EXPECT_EQ(m->geom_friction[3 * g], 0.6);  // the motion's mu
    EXPECT_EQ(m->geom_friction[3 * g + 1], m->geom_friction[3 * sole + 1]);
    EXPECT_EQ(m->geom_friction[3 * g + 2], m->geom_friction[3 * sole + 2]);
    EXPECT_GT(m->geom_priority[g], m->geom_priority[sole]);  // its friction wins
    EXPECT_EQ(m->geom_condim[g], 6);
    for (int k = 0; k < mjNREF; ++k)
      EXPECT_EQ(m->geom_solref[mjNREF * g + k], m->geom_solref[mjNREF * sole + k]);
    for (int k = 0; k < mjNIMP; ++k)
      EXPECT_EQ(m->geom_solimp[mjNIMP * g + k], m->geom_solimp[mjNIMP * sole + k]);
  }
  EXPECT_EQ(env, 1 + 8);  // the floor and one support per distinct foot contact
  EXPECT_GE(mj_name2id(m, mjOBJ_CAMERA, "mcpc_overview"), 0);
  EXPECT_GE(m->nlight, 1);
}

TEST(Scene, HumanoidStandsOnAGeneratedFloor) {
  const LoadedScene scene(load("walk_flat"));
  MujocoRobot robot(scene_params(scene.scene()));
  test::stand_in_crouch(robot, 1.0);
  const GroundTruth& gt = robot.ground_truth();
  EXPECT_EQ(gt.foreign_contacts, 0) << gt.first_foreign_geom;
  EXPECT_EQ(gt.physics_warnings, 0);
  const double weight = gt.total_mass * kGravity;
  EXPECT_NEAR(gt.limb_contact_wrench[0](2) + gt.limb_contact_wrench[1](2), weight, 0.01 * weight);
  // As on the model's own floor (tests/robot/test_model_files.cpp): the pelvis settles.
  MujocoRobot reference(test::humanoid_params());
  test::stand_in_crouch(reference, 1.0);
  const Vector3d p0 = robot.keyframe_configuration("crouch").base_position;
  EXPECT_LT((gt.base_position - p0).norm(), 0.01);
  // and it ends where it ends on the model's own floor (mu 1.0 there, 0.6 here) to 1 mm.
  EXPECT_LT((gt.base_position - reference.ground_truth().base_position).norm(), 0.001);
}

TEST(Scene, MovingContactsFollowTheirPeriodicMotion) {
  const motion::Motion motion = load("moving_floors");
  const Scene scene = make_scene(motion, options());
  MujocoRobot robot(scene_params(scene));
  SceneAnimator animator(motion, robot.model());
  EXPECT_EQ(animator.num_moving(), 4);
  robot.set_pre_step_hook(&SceneAnimator::hook, &animator);
  robot.reset(robot.keyframe_configuration("crouch"));
  const JointCommands cmd = robot.keyframe_command("crouch");
  test::AllocationScope scope;
  test::hold(robot, cmd, 0.7);
  EXPECT_EQ(scope.count(), 0u);
  // Before the last physics step the hook moved every mocap target to its contact's pose then;
  // the surface is a dynamic body welded to it (so that it has a velocity and friction carries
  // what stands on it). The weld (solref time constant tau = 0.004 s) makes it lag by about
  // v tau: v <= 2 pi 0.02 m / 2 s = 0.063 m/s gives 0.25 mm, the 2 deg rotations at a 0.15 m
  // lever less than 0.1 mm, hence 0.5 mm on the rays below.
  const double t = robot.time() - robot.params().physics_dt;
  const mjModel* m = robot.model();
  mjtByte group[mjNGROUP] = {0, 0, 0, 0, 0, 0};
  group[options().env_group] = 1;
  int moving = 0;
  for (int limb = 0; limb < 4; ++limb) {
    const ContactSpec& c = motion.sequence.phases(limb)[0].contact;
    const robot::Pose pose = c.pose_at(t);
    const Vector3d n = pose.rotation.col(2);
    EXPECT_GT((pose.position - c.pose.position).norm(), 1e-3);  // it has moved
    const Vector3d centre = pose.act(c.local_centre());
    int geom = -1;
    const Vector3d from = centre + 0.03 * n, dir = -n;
    const double d = mj_ray(m, robot.data(), from.data(), dir.data(), group, 1, -1, &geom);
    EXPECT_NEAR(d, 0.03, 5e-4) << limb;
    ASSERT_GE(geom, 0);
    // A dynamic body (free joint) moving with the contact's velocity (lag as above: 1 mm/s
    // plus 5 %).
    const int body = m->geom_bodyid[geom];
    ASSERT_EQ(m->body_jntnum[body], 1) << limb;
    ASSERT_EQ(m->jnt_type[m->body_jntadr[body]], mjJNT_FREE) << limb;
    const mjtNum* qv = robot.data()->qvel + m->jnt_dofadr[m->body_jntadr[body]];
    const Vector3d v(qv[0], qv[1], qv[2]);
    const Vector3d v_ref = c.velocity_at(robot.time()).head<3>();
    EXPECT_LT((v - v_ref).norm(), 1e-3 + 0.05 * v_ref.norm()) << limb << ": " << v.transpose();
    moving += m->body_mocapid[body] < 0 ? 1 : 0;
  }
  EXPECT_EQ(moving, 4);
}

TEST(Scene, GraspPhasesGetInactiveWeldsFromTheHandToTheBar) {
  const motion::Motion motion = load("ladder");
  const Scene scene = make_scene(motion, options());
  int grasp_phases = 0;
  for (int limb = 0; limb < 4; ++limb) {
    for (const motion::LimbPhase& ph : motion.sequence.phases(limb)) {
      grasp_phases += ph.kind == PhaseKind::kContact && ph.contact.kind == ContactKind::kGrasp;
    }
  }
  EXPECT_EQ(grasp_phases, 6);
  ASSERT_EQ(static_cast<int>(scene.grasp_welds.size()), grasp_phases);
  MujocoRobot robot(scene_params(scene));
  for (const SceneGraspWeld& w : scene.grasp_welds) {
    const int eq = robot.find_weld(w.name);
    ASSERT_GE(eq, 0) << w.name;
    EXPECT_EQ(robot.weld_limb(eq), w.limb);
    EXPECT_FALSE(robot.weld_active(eq));
    EXPECT_TRUE(robot.weld_is_hinge(eq));  // the default grip: two connects
    // The second connect of the hinge is reached through the first, not as a grasp of its own.
    EXPECT_LT(robot.find_weld(w.name + kGraspHingeSuffix), 0);
    const int hand = robot.model()->eq_obj1id[eq];
    EXPECT_STREQ(robot.model()->names + robot.model()->name_bodyadr[hand],
                 w.limb == 2 ? "l_hand" : "r_hand");
  }
  // With grasp_hinge = false every grasp is one weld.
  SceneOptions o = options();
  o.grasp_hinge = false;
  const Scene welded = make_scene(motion, o);
  MujocoRobot welded_robot(scene_params(welded));
  for (const SceneGraspWeld& w : welded.grasp_welds) {
    const int eq = welded_robot.find_weld(w.name);
    ASSERT_GE(eq, 0) << w.name;
    EXPECT_FALSE(welded_robot.weld_is_hinge(eq));
    EXPECT_EQ(welded_robot.model()->eq_type[eq], mjEQ_WELD);
  }
}

/// The MJCF text of the geom named `name` in a scene.
std::string geom_text(const Scene& scene, const std::string& name) {
  const std::size_t at = scene.xml.find("<geom name=\"" + name + "\"");
  if (at == std::string::npos) return "";
  return scene.xml.substr(at, scene.xml.find("/>", at) - at);
}

/// The board of `scene` that carries contact `c` of the motion (nullptr: none).
const SceneTerrainBoard* board_of(const motion::Motion& motion, const Scene& scene,
                                  const ContactSpec& c) {
  for (const SceneTerrainBoard& b : scene.terrain) {
    for (const std::array<int, 2>& lp : b.contacts) {
      const ContactSpec& member =
          motion.sequence.phases(lp[0])[static_cast<std::size_t>(lp[1])].contact;
      if (member.pose.position == c.pose.position && member.pose.rotation == c.pose.rotation) {
        return &b;
      }
    }
  }
  return nullptr;
}

TEST(Scene, TerrainMovesOnlyTheFootholdSupportsWithinItsBounds) {
  SceneOptions o = options();
  o.terrain.seed = 11;
  o.terrain.height = 0.03;
  o.terrain.tilt_deg = 4.0;
  const double max_tilt = o.terrain.tilt_deg * M_PI / 180.0;
  int boards = 0;
  for (const char* name : {"walk_flat", "walk_stairs", "walk_ramp", "handrail_stairs", "ladder",
                           "scaffold_wall", "hands_support_swing", "moving_floors"}) {
    const motion::Motion motion = load(name);
    const Scene nominal = make_scene(motion, options());
    const LoadedScene s(motion, o);
    const Scene& moved = s.scene();
    // The motion, and so the controller, keeps its nominal contacts.
    const motion::Motion fresh = load(name);
    const std::vector<const ContactSpec*> now = contacts_of(motion, false),
                                          before = contacts_of(fresh, false);
    ASSERT_EQ(now.size(), before.size());
    for (std::size_t i = 0; i < now.size(); ++i) {
      EXPECT_EQ(now[i]->pose.position, before[i]->pose.position) << name;
      EXPECT_EQ(now[i]->pose.rotation, before[i]->pose.rotation) << name;
    }
    // The same elements; walls and bars exactly as without the terrain.
    ASSERT_EQ(moved.elements.size(), nominal.elements.size()) << name;
    for (std::size_t i = 0; i < moved.elements.size(); ++i) {
      const SceneElement& e = moved.elements[i];
      EXPECT_EQ(e.name, nominal.elements[i].name) << name;
      EXPECT_EQ(e.kind, nominal.elements[i].kind) << name << " " << e.name;
      if (e.kind == SceneElement::Kind::kPlate || e.kind == SceneElement::Kind::kBar) {
        EXPECT_EQ(geom_text(moved, e.name), geom_text(nominal, e.name)) << name;
        EXPECT_FALSE(geom_text(moved, e.name).empty()) << name << " " << e.name;
      }
    }
    EXPECT_EQ(moved.grasp_welds.size(), nominal.grasp_welds.size()) << name;
    EXPECT_LE(moved.floor_height, nominal.floor_height) << name;
    // Boards: foothold supports of no contact at the start, moved within the bounds.
    const double t0 = motion.sequence.start_time();
    for (const SceneTerrainBoard& b : moved.terrain) {
      ++boards;
      EXPECT_LE(std::abs(b.raise), o.terrain.height) << name;
      EXPECT_LE(std::abs(b.tilt), max_tilt) << name;
      EXPECT_NEAR(b.axis.norm(), 1.0, 1e-12) << name;
      EXPECT_EQ(b.axis.z(), 0.0) << name;  // horizontal
      Vector3d centre = Vector3d::Zero();
      bool foot = false;
      for (const std::array<int, 2>& lp : b.contacts) {
        const motion::LimbPhase& ph =
            motion.sequence.phases(lp[0])[static_cast<std::size_t>(lp[1])];
        ASSERT_EQ(ph.kind, PhaseKind::kContact);
        EXPECT_EQ(ph.contact.kind, ContactKind::kSurface) << name;
        EXPECT_TRUE(ph.contact.motion.is_static()) << name;
        EXPECT_GT(ph.start, t0) << name << ": a board under a contact of the start";
        foot = foot || is_foot(lp[0]);
        centre += ph.contact.nominal_centre() / static_cast<double>(b.contacts.size());
      }
      EXPECT_TRUE(foot) << name;
      EXPECT_LT((b.centre - centre).norm(), 1e-12) << name;
      // The rigid motion: the centre raised by `raise`, turned by `tilt` about `axis`.
      EXPECT_LT((b.transform.act(b.centre) - b.centre - b.raise * Vector3d::UnitZ()).norm(), 1e-12);
      EXPECT_LT(
          (b.transform.rotation - Eigen::AngleAxisd(b.tilt, b.axis).toRotationMatrix()).norm(),
          1e-12);
    }
    // Every surface contact lies on the environment: moved with its board, or where it was.
    for (const ContactSpec* c : contacts_of(motion, false)) {
      if (c->kind != ContactKind::kSurface) continue;
      const SceneTerrainBoard* b = board_of(motion, moved, *c);
      const ContactSpec on = b ? b->apply(*c) : *c;
      if (b) {
        // A contact at r from its board's centre rises by at most height + r sin(tilt).
        const double r = (c->nominal_centre() - b->centre).norm();
        EXPECT_LE(std::abs(on.nominal_centre().z() - c->nominal_centre().z()),
                  o.terrain.height + r * std::sin(max_tilt) + 1e-12)
            << name;
      }
      const Vector3d n = on.pose.rotation.col(2);
      int geom = -1;
      const Vector3d from = on.nominal_centre() + 0.03 * n;
      const double d = s.ray(from, -n, &geom);
      ASSERT_GE(geom, 0) << name;
      EXPECT_NEAR(d, 0.03, 1e-3) << name << " at " << c->nominal_centre().transpose();
      if (c->motion.is_static()) {
        const Vector3d normal =
            face_normal(s.robot().model(), s.robot().data(), geom, from - d * n);
        EXPECT_GT(normal.dot(n), std::cos(1e-6))
            << name << " at " << c->nominal_centre().transpose();
      }
    }
  }
  EXPECT_GT(boards, 10);

  // walk_flat: the right foot's half step (rf1, 0.15 m ahead of rf0) lands within rf0's sole, on
  // the board of the start, which stays; lf6 and lf8 (the closing half step) share one board;
  // lf2, rf3, lf4, rf5 and rf7 have one each.
  const motion::Motion flat = load("walk_flat");
  const Scene scene = make_scene(flat, o);
  ASSERT_EQ(scene.terrain.size(), 6u);
  int shared = 0;
  for (const SceneTerrainBoard& b : scene.terrain) {
    shared += b.contacts.size() == 2u;
    for (const std::array<int, 2>& lp : b.contacts)
      EXPECT_FALSE(lp[0] == 1 && lp[1] == 2) << "rf1 moved";
  }
  EXPECT_EQ(shared, 1);
  // The draws are spread over the bounds, not stuck at 0.
  double max_raise = 0.0, max_angle = 0.0;
  for (const SceneTerrainBoard& b : scene.terrain) {
    mcpc::test::keep_max(max_raise, std::abs(b.raise));
    mcpc::test::keep_max(max_angle, std::abs(b.tilt));
  }
  EXPECT_GT(max_raise, 0.3 * o.terrain.height);
  EXPECT_GT(max_angle, 0.3 * max_tilt);
  // Deterministic for a seed; another seed, another floor; without a terrain, the nominal scene.
  EXPECT_EQ(make_scene(flat, o).xml, scene.xml);
  SceneOptions other = o;
  other.terrain.seed = 12;
  EXPECT_NE(make_scene(flat, other).xml, scene.xml);
  EXPECT_EQ(make_scene(flat, options()).xml, make_scene_xml(flat, options()));
  EXPECT_TRUE(make_scene(flat, options()).terrain.empty());
}

TEST(Scene, InvalidTerrainNamesTheField) {
  const motion::Motion motion = load("walk_flat");
  for (const auto& [height, tilt, field] :
       {std::make_tuple(-0.01, 0.0, "terrain.height"), std::make_tuple(0.3, 0.0, "terrain.height"),
        std::make_tuple(std::nan(""), 0.0, "terrain.height"),
        std::make_tuple(0.0, -1.0, "terrain.tilt_deg"),
        std::make_tuple(0.0, 31.0, "terrain.tilt_deg")}) {
    SceneOptions o = options();
    o.terrain.height = height;
    o.terrain.tilt_deg = tilt;
    try {
      make_scene(motion, o);
      FAIL() << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("SceneOptions.") + field), std::string::npos)
          << e.what();
    }
  }
}

TEST(Scene, InvalidOptionsNameTheField) {
  const motion::Motion motion = load("walk_flat");
  SceneOptions o = options();
  o.support_margin = -0.1;
  try {
    make_scene(motion, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("support_margin"), std::string::npos);
  }
  o = options();
  o.robot_mjcf = "/nonexistent/robot.xml";
  try {
    make_scene(motion, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.xml"), std::string::npos);
  }
}

}  // namespace
}  // namespace mcpc::sim
