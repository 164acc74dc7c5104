// ODE model of the field and the Cye robots. Design notes (docs/sim.md has the measurements):
// - Wheels are not bodies. Each driven wheel is a contact point under the drive unit whose
//   friction direction is the wheel's rolling direction and whose contact "motion" is the wheel's
//   surface speed (a conveyor-belt contact). That is a velocity-controlled wheel with traction
//   limited by friction, and it costs one contact (3 rows) instead of a body, a hinge and a contact.
//   Passive wheels are contacts with low friction along and high friction across their direction.
// - Ground contacts are computed directly (sphere over plane) for the support points and the ball;
//   a box only meets the ground when its bounding box reaches it (a tipped robot). Everything else
//   goes through one broad-phase space with category bits, so walls never test against walls and
//   parts of one robot never test against each other.
// - Only dWorldQuickStep; ODE's global random seed (used by QuickStep's constraint reordering) is
//   saved and restored around each step so that two worlds in one thread do not disturb each other.
#include "roleswap/sim/world.hpp"

#include <ode/ode.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "roleswap/hash.hpp"

#ifndef dDOUBLE
#error "roleswap::sim needs ODE built in double precision (dDOUBLE)"
#endif

namespace roleswap::sim {

double wrap_angle(double a) {
  constexpr double kPi = 3.14159265358979323846;
  a = std::fmod(a + kPi, 2 * kPi);
  if (a <= 0) a += 2 * kPi;
  return a - kPi;
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// ODE is initialised once per process while any World exists (dInitODE2/dCloseODE pair).
std::mutex g_ode_mutex;
int g_ode_users = 0;

void acquire_ode() {
  std::lock_guard<std::mutex> lock(g_ode_mutex);
  if (g_ode_users++ == 0) {
    if (!dInitODE2(0)) {
      --g_ode_users;
      throw std::runtime_error("dInitODE2 failed");
    }
    if (!dCheckConfiguration("ODE_double_precision")) {
      dCloseODE();
      --g_ode_users;
      throw std::runtime_error("libode is not built in double precision");
    }
  }
  dAllocateODEDataForThread(dAllocateMaskAll);
}

void release_ode() {
  std::lock_guard<std::mutex> lock(g_ode_mutex);
  if (--g_ode_users == 0) dCloseODE();
}

enum Category : unsigned long {
  kCatWall = 1,
  kCatRobot = 2,
  kCatBall = 4,
};

enum class GeomKind : std::uint8_t { wall, drive, scoop, trailer, ball };

struct GeomTag {
  GeomKind kind = GeomKind::wall;
  int robot = -1;
};

struct SupportPoint {
  double x, y, z;   // in the body frame: centre of the wheel sphere
  double radius;
};

}  // namespace

struct RobotBodies {
  dBodyID drive = nullptr;
  dBodyID trailer = nullptr;
  dJointID hitch = nullptr;
  std::vector<dGeomID> drive_geoms;
  std::vector<dGeomID> trailer_geoms;
  double cmd_left = 0, cmd_right = 0;   // commanded surface speeds
  double act_left = 0, act_right = 0;   // motor speeds after the ramp
  // WheelModel::bodies only: left, right drive wheels, then left, right trailer wheels.
  std::array<dBodyID, 4> wheel{};
  std::array<dJointID, 4> axle{};
  bool flipped = false;
  bool past_stop = false;
};

struct World::Impl {
  dWorldID world = nullptr;
  dSpaceID space = nullptr;
  dGeomID ground = nullptr;
  dJointGroupID contacts = nullptr;
  dBodyID ball = nullptr;
  dGeomID ball_geom = nullptr;
  std::vector<dGeomID> walls;
  std::vector<RobotBodies> robots;
  std::vector<GeomTag> tags;  // stable storage: reserved up front, geoms point into it
  std::vector<std::uint8_t> pair_contact;  // robot_count^2
  std::vector<std::uint8_t> bumped;        // per robot, drive unit touched a wall or robot
  unsigned long ode_seed = 0x5eed;
  // Body-frame geometry.
  double axle_ahead = 0.02;  // the drive unit's mass centre is this far behind its axle
  std::array<SupportPoint, 3> drive_support{};
  std::array<SupportPoint, 2> trailer_support{};
  std::array<double, 3> trailer_hitch_local{};  // the hitch in the trailer body frame
  double trailer_origin_z = 0;
  double trailer_com_behind = 0.25;
  const WorldConfig* cfg = nullptr;
  WorldStats* stats = nullptr;

  GeomTag* new_tag(GeomKind kind, int robot) {
    if (tags.size() == tags.capacity()) throw std::logic_error("geom tag storage exhausted");
    tags.push_back({kind, robot});
    return &tags.back();
  }

  void add_contact(dBodyID b1, dBodyID b2, const dContact& c) {
    stats->max_penetration = std::max(stats->max_penetration, static_cast<double>(c.geom.depth));
    dJointID j = dJointCreateContact(world, contacts, &c);
    dJointAttach(j, b1, b2);
    ++stats->contacts;
  }

  static void near_callback(void* data, dGeomID g1, dGeomID g2);
  void collide_pair(dGeomID g1, dGeomID g2);
  void ground_contacts();
};

void World::Impl::near_callback(void* data, dGeomID g1, dGeomID g2) {
  static_cast<World::Impl*>(data)->collide_pair(g1, g2);
}

void World::Impl::collide_pair(dGeomID g1, dGeomID g2) {
  const auto* t1 = static_cast<const GeomTag*>(dGeomGetData(g1));
  const auto* t2 = static_cast<const GeomTag*>(dGeomGetData(g2));
  if (t1->robot >= 0 && t1->robot == t2->robot) return;  // parts of one robot
  if (t1->kind == GeomKind::wall && t2->kind == GeomKind::wall) return;
  ++stats->narrow_tests;
  const int max_contacts = std::clamp(cfg->physics.max_contacts_per_pair, 1, 8);
  std::array<dContact, 8> cs;
  const int n = dCollide(g1, g2, max_contacts, &cs[0].geom, sizeof(dContact));
  if (n <= 0) return;
  const bool with_ball = t1->kind == GeomKind::ball || t2->kind == GeomKind::ball;
  const bool wall = t1->kind == GeomKind::wall || t2->kind == GeomKind::wall;
  dSurfaceParameters s{};
  if (with_ball && wall) {
    s.mode = dContactBounce | dContactApprox1;
    s.mu = cfg->ball.wall_mu;
    s.bounce = cfg->ball.wall_bounce;
  } else if (with_ball) {
    s.mode = dContactBounce | dContactApprox1;
    s.mu = cfg->ball.robot_mu;
    s.bounce = cfg->ball.robot_bounce;
  } else {
    s.mode = dContactApprox1;
    s.mu = 0.3;  // plastic shells and walls slide on each other
  }
  s.bounce_vel = cfg->ball.bounce_threshold;
  if (!with_ball) {
    const bool drive1 = t1->kind == GeomKind::drive || t1->kind == GeomKind::scoop;
    const bool drive2 = t2->kind == GeomKind::drive || t2->kind == GeomKind::scoop;
    if (drive1) bumped[static_cast<std::size_t>(t1->robot)] = 1;
    if (drive2) bumped[static_cast<std::size_t>(t2->robot)] = 1;
  }
  if (t1->robot >= 0 && t2->robot >= 0) {
    const auto rc = static_cast<std::size_t>(robots.size());
    pair_contact[static_cast<std::size_t>(t1->robot) * rc + static_cast<std::size_t>(t2->robot)] = 1;
    pair_contact[static_cast<std::size_t>(t2->robot) * rc + static_cast<std::size_t>(t1->robot)] = 1;
  }
  dBodyID b1 = dGeomGetBody(g1), b2 = dGeomGetBody(g2);
  for (int i = 0; i < n; ++i) {
    cs[static_cast<std::size_t>(i)].surface = s;
    add_contact(b1, b2, cs[static_cast<std::size_t>(i)]);
  }
}

namespace {

// Contact of a sphere (a support point) with the ground plane z = 0, body as body 1.
bool sphere_ground(dBodyID body, const SupportPoint& p, dContact& c) {
  dVector3 w;
  dBodyGetRelPointPos(body, p.x, p.y, p.z, w);
  const double depth = p.radius - w[2];
  if (depth < 0) return false;
  c.geom.pos[0] = w[0];
  c.geom.pos[1] = w[1];
  c.geom.pos[2] = w[2] - p.radius;
  c.geom.normal[0] = 0;
  c.geom.normal[1] = 0;
  c.geom.normal[2] = 1;
  c.geom.depth = depth;
  c.geom.g1 = nullptr;
  c.geom.g2 = nullptr;
  return true;
}

// The body's x axis projected onto the ground, normalised; false if the body stands on its end.
bool ground_heading(dBodyID body, dVector3 out) {
  const dReal* r = dBodyGetRotation(body);
  const double x = r[0], y = r[4];
  const double n = std::hypot(x, y);
  if (n < 1e-6) return false;
  out[0] = x / n;
  out[1] = y / n;
  out[2] = 0;
  return true;
}

}  // namespace

void World::Impl::ground_contacts() {
  const RobotParams& rp = cfg->robot;
  for (RobotBodies& r : robots) {
    if (cfg->wheels == WheelModel::bodies) {
      // Straightforward model: each wheel body on the ground with isotropic friction.
      for (std::size_t k = 0; k < 4; ++k) {
        if (!r.wheel[k]) continue;
        const double radius = k < 2 ? rp.wheel_radius : rp.trailer_wheel_radius;
        dContact c{};
        if (!sphere_ground(r.wheel[k], SupportPoint{0, 0, 0, radius}, c)) continue;
        c.surface.mode = dContactApprox1;
        c.surface.mu = k < 2 ? rp.wheel_mu : rp.trailer_wheel_lateral_mu;
        add_contact(r.wheel[k], nullptr, c);
      }
      dContact c{};
      if (sphere_ground(r.drive, drive_support[2], c)) add_contact(r.drive, nullptr, c);  // caster
    } else {
    dVector3 fwd = {0, 0, 0, 0};
    const bool has_fwd = ground_heading(r.drive, fwd);
    for (std::size_t k = 0; k < drive_support.size(); ++k) {
      dContact c{};
      if (!sphere_ground(r.drive, drive_support[k], c)) continue;
      if (k < 2 && has_fwd) {
        // Driven wheel: along fdir1 the contact point must move at the wheel's surface speed.
        // Along the wheel the force is the motor's limit (absolute: Approx1 only on the lateral
        // direction), which lies below the traction limit: a blocked Cye stalls, it does not spin.
        c.surface.mode = dContactMu2 | dContactFDir1 | dContactMotion1 | dContactApprox1_2;
        c.surface.mu = rp.wheel_max_force;
        c.surface.mu2 = rp.wheel_mu;
        c.surface.motion1 = k == 0 ? r.act_left : r.act_right;
        c.fdir1[0] = fwd[0];
        c.fdir1[1] = fwd[1];
        c.fdir1[2] = 0;
      } else {
        c.surface.mode = 0;
        c.surface.mu = 0;  // caster: normal row only
      }
      add_contact(r.drive, nullptr, c);
    }
    if (r.trailer) {
      dVector3 tf = {0, 0, 0, 0};
      const bool has_tf = ground_heading(r.trailer, tf);
      for (const SupportPoint& p : trailer_support) {
        dContact c{};
        if (!sphere_ground(r.trailer, p, c)) continue;
        if (has_tf) {
          c.surface.mode = dContactMu2 | dContactFDir1 | dContactApprox1;
          c.surface.mu = rp.trailer_rolling_mu;
          c.surface.mu2 = rp.trailer_wheel_lateral_mu;
          c.fdir1[0] = tf[0];
          c.fdir1[1] = tf[1];
          c.fdir1[2] = 0;
        } else {
          c.surface.mode = dContactApprox1;
          c.surface.mu = rp.trailer_wheel_lateral_mu;
        }
        add_contact(r.trailer, nullptr, c);
      }
    }
    }
    // Boxes meet the ground only when a robot is tipped far enough for them to reach it.
    auto box_ground = [&](const std::vector<dGeomID>& geoms) {
      for (dGeomID g : geoms) {
        dReal aabb[6];
        dGeomGetAABB(g, aabb);
        if (aabb[4] > 0.002) continue;
        ++stats->narrow_tests;
        std::array<dContact, 4> cs;
        const int n = dCollide(g, ground, 4, &cs[0].geom, sizeof(dContact));
        for (int i = 0; i < n; ++i) {
          auto& c = cs[static_cast<std::size_t>(i)];
          c.surface = dSurfaceParameters{};
          c.surface.mode = dContactApprox1;
          c.surface.mu = 0.5;
          add_contact(dGeomGetBody(g), nullptr, c);
        }
      }
    };
    box_ground(r.drive_geoms);
    box_ground(r.trailer_geoms);
  }
  // The ball on the carpet: sliding friction, rolling and spinning resistance, a little bounce.
  const BallParams& bp = cfg->ball;
  dContact c{};
  if (sphere_ground(ball, SupportPoint{0, 0, 0, bp.radius}, c)) {
    c.surface.mode = dContactRolling | dContactBounce | dContactApprox1;
    c.surface.mu = bp.ground_mu;
    c.surface.rho = bp.rolling_resistance * bp.radius;
    c.surface.rho2 = bp.rolling_resistance * bp.radius;
    c.surface.rhoN = bp.spin_resistance;
    c.surface.bounce = bp.ground_bounce;
    c.surface.bounce_vel = bp.bounce_threshold;
    add_contact(ball, nullptr, c);
  }
}

World::World(const WorldConfig& config) : config_(config), impl_(std::make_unique<Impl>()) {
  if (config_.robots_per_team < 1 || config_.robots_per_team > 8)
    throw std::invalid_argument("robots_per_team must be 1..8");
  if (!(config_.physics.step > 0 && config_.physics.step <= 0.01))
    throw std::invalid_argument("physics step must be in (0, 0.01] s");
  if (config_.physics.quickstep_iterations < 1)
    throw std::invalid_argument("quickstep_iterations must be >= 1");
  acquire_ode();
  Impl& m = *impl_;
  m.cfg = &config_;
  m.stats = &stats_;
  const FieldParams& f = config_.field;
  const RobotParams& rp = config_.robot;
  const PhysicsParams& ph = config_.physics;
  const int n_robots = robot_count();
  m.tags.reserve(16 + static_cast<std::size_t>(n_robots) * 8);
  m.pair_contact.assign(static_cast<std::size_t>(n_robots * n_robots), 0);
  m.bumped.assign(static_cast<std::size_t>(n_robots), 0);

  m.world = dWorldCreate();
  dWorldSetGravity(m.world, 0, 0, -ph.gravity);
  dWorldSetERP(m.world, ph.erp);
  dWorldSetCFM(m.world, ph.cfm);
  dWorldSetQuickStepNumIterations(m.world, ph.quickstep_iterations);
  dWorldSetQuickStepW(m.world, ph.quickstep_sor);
  dWorldSetContactSurfaceLayer(m.world, ph.contact_surface_layer);
  dWorldSetContactMaxCorrectingVel(m.world, ph.contact_max_correcting_vel);
  dWorldSetAutoDisableFlag(m.world, 0);
  m.contacts = dJointGroupCreate(0);
  switch (config_.space) {
    case SpaceKind::simple: m.space = dSimpleSpaceCreate(nullptr); break;
    case SpaceKind::hash:
      m.space = dHashSpaceCreate(nullptr);
      dHashSpaceSetLevels(m.space, -2, 4);
      break;
    case SpaceKind::sweep_and_prune: m.space = dSweepAndPruneSpaceCreate(nullptr, dSAP_AXES_XYZ); break;
  }
  m.ground = dCreatePlane(nullptr, 0, 0, 1, 0);

  // Walls: sides, end walls beside the goals, goal pockets (back and sides).
  const double hl = f.half_length(), hw = f.half_width(), t = f.wall_thickness, h = f.wall_height;
  const double gw = f.goal_width / 2, gd = f.goal_depth;
  auto wall = [&](double cx, double cy, double lx, double ly) {
    dGeomID g = dCreateBox(m.space, lx, ly, h);
    dGeomSetPosition(g, cx, cy, h / 2);
    dGeomSetCategoryBits(g, kCatWall);
    dGeomSetCollideBits(g, kCatRobot | kCatBall);
    dGeomSetData(g, m.new_tag(GeomKind::wall, -1));
    m.walls.push_back(g);
  };
  const double total_len = 2 * (hl + gd + t);
  for (double s : {-1.0, 1.0}) {
    wall(0, s * (hw + t / 2), total_len, t);                                  // side wall
    const double end_len = hw - gw;
    for (double side : {-1.0, 1.0})
      wall(s * (hl + t / 2), side * (gw + end_len / 2), t, end_len);           // end wall
    wall(s * (hl + gd + t / 2), 0, t, 2 * (gw + t));                          // goal back
    for (double side : {-1.0, 1.0}) wall(s * (hl + gd / 2), side * (gw + t / 2), gd, t);  // goal sides
  }

  // Ball: a thin shell.
  {
    const BallParams& bp = config_.ball;
    m.ball = dBodyCreate(m.world);
    dMass mass;
    const double i = bp.inertia_factor * bp.mass * bp.radius * bp.radius;
    dMassSetParameters(&mass, bp.mass, 0, 0, 0, i, i, i, 0, 0, 0);
    dBodySetMass(m.ball, &mass);
    dBodySetLinearDamping(m.ball, bp.linear_damping);
    m.ball_geom = dCreateSphere(m.space, bp.radius);
    dGeomSetBody(m.ball_geom, m.ball);
    dGeomSetCategoryBits(m.ball_geom, kCatBall);
    dGeomSetCollideBits(m.ball_geom, kCatWall | kCatRobot);
    dGeomSetData(m.ball_geom, m.new_tag(GeomKind::ball, -1));
    place_ball(0, 0);
  }

  // Robot geometry in body frames. The drive unit's body origin is its mass centre, axle_ahead
  // behind the wheel axle; its pose is the axle centre (the point it turns about).
  const double z0 = rp.wheel_radius;  // height of the drive body origin
  const double ax = m.axle_ahead;
  m.drive_support[0] = {ax, rp.wheel_track / 2, 0, rp.wheel_radius};   // left wheel
  m.drive_support[1] = {ax, -rp.wheel_track / 2, 0, rp.wheel_radius};  // right wheel
  m.drive_support[2] = {ax - rp.caster_offset, 0, rp.caster_radius - z0, rp.caster_radius};
  // Trailer: mass centre trailer_com_behind the hitch, between hitch and axle.
  const double deck_bottom = rp.trailer_clearance, deck_top = deck_bottom + rp.trailer_height;
  m.trailer_origin_z = (deck_bottom + deck_top) / 2 - 0.02;
  m.trailer_com_behind = 0.25 * rp.trailer_length / 0.45;
  m.trailer_hitch_local = {m.trailer_com_behind, 0, z0 - m.trailer_origin_z};
  const double axle_local = m.trailer_com_behind - rp.trailer_axle;
  for (std::size_t k = 0; k < 2; ++k)
    m.trailer_support[k] = {axle_local, (k == 0 ? 1 : -1) * rp.trailer_wheel_track / 2,
                            rp.trailer_wheel_radius - m.trailer_origin_z, rp.trailer_wheel_radius};

  m.robots.resize(static_cast<std::size_t>(n_robots));
  for (int i = 0; i < n_robots; ++i) {
    RobotBodies& r = m.robots[static_cast<std::size_t>(i)];
    auto robot_geom = [&](dGeomID g, dBodyID body, GeomKind kind, double ox, double oy, double oz,
                          std::vector<dGeomID>& list) {
      dGeomSetBody(g, body);
      dGeomSetOffsetPosition(g, ox, oy, oz);
      dGeomSetCategoryBits(g, kCatRobot);
      dGeomSetCollideBits(g, kCatWall | kCatRobot | kCatBall);
      dGeomSetData(g, m.new_tag(kind, i));
      list.push_back(g);
    };
    r.drive = dBodyCreate(m.world);
    dMass dm;
    dMassSetBoxTotal(&dm, rp.drive_mass, rp.drive_length, rp.drive_width, rp.drive_height);
    dBodySetMass(r.drive, &dm);
    const double box_cz = rp.drive_clearance + rp.drive_height / 2 - z0;
    robot_geom(dCreateBox(m.space, rp.drive_length, rp.drive_width, rp.drive_height), r.drive,
               GeomKind::drive, ax, 0, box_cz, r.drive_geoms);
    // Scoop lips either side of the ball.
    const double lip_x = ax + rp.drive_length / 2 + rp.scoop_depth / 2;
    const double lip_y = rp.scoop_inner_width / 2 + rp.scoop_lip_thickness / 2;
    const double lip_z = rp.drive_clearance + rp.scoop_lip_height / 2 - z0;
    for (double s : {-1.0, 1.0})
      robot_geom(dCreateBox(m.space, rp.scoop_depth, rp.scoop_lip_thickness, rp.scoop_lip_height),
                 r.drive, GeomKind::scoop, lip_x, s * lip_y, lip_z, r.drive_geoms);
    if (rp.with_trailer) {
      r.trailer = dBodyCreate(m.world);
      dMass tm;
      dMassSetBoxTotal(&tm, rp.trailer_mass, rp.trailer_length, rp.trailer_width,
                       deck_top - rp.trailer_wheel_radius);
      dBodySetMass(r.trailer, &tm);
      // Deck over the whole length (it rides above the drive unit) ...
      const double deck_cx = m.trailer_com_behind - rp.trailer_length / 2;
      robot_geom(dCreateBox(m.space, rp.trailer_length, rp.trailer_width, rp.trailer_height),
                 r.trailer, GeomKind::trailer, deck_cx, 0,
                 (deck_bottom + deck_top) / 2 - m.trailer_origin_z, r.trailer_geoms);
      // ... and a skirt down to the ground behind the drive unit's swing circle, so that other
      // robots and the ball cannot pass under it.
      const double swing = std::hypot(rp.drive_length / 2 + ax, rp.drive_width / 2) + 0.01;
      const double skirt_len = rp.trailer_length - swing;
      if (skirt_len > 0.02) {
        const double skirt_bottom = 0.02, skirt_top = deck_bottom;
        robot_geom(dCreateBox(m.space, skirt_len, rp.trailer_width, skirt_top - skirt_bottom),
                   r.trailer, GeomKind::trailer, m.trailer_com_behind - swing - skirt_len / 2, 0,
                   (skirt_bottom + skirt_top) / 2 - m.trailer_origin_z, r.trailer_geoms);
      }
      r.hitch = dJointCreateHinge(m.world, nullptr);
    }
    place_robot(i, Pose2{-1.0 - 0.8 * i, 0, 0});
    if (r.hitch) {
      dJointAttach(r.hitch, r.drive, r.trailer);
      const RobotState s = robot(i);
      dJointSetHingeAnchor(r.hitch, s.pose.x, s.pose.y, z0);
      dJointSetHingeAxis(r.hitch, 0, 0, 1);
      dJointSetHingeParam(r.hitch, dParamLoStop, -rp.hitch_stop);
      dJointSetHingeParam(r.hitch, dParamHiStop, rp.hitch_stop);
      dJointSetHingeParam(r.hitch, dParamBounce, 0.0);
      dJointSetHingeParam(r.hitch, dParamStopERP, 0.4);
      dJointSetHingeParam(r.hitch, dParamStopCFM, 1e-6);
    }
    if (config_.wheels == WheelModel::bodies) {
      for (std::size_t k = 0; k < 4; ++k) {
        dBodyID parent = k < 2 ? r.drive : r.trailer;
        if (!parent) continue;
        const SupportPoint& sp = k < 2 ? m.drive_support[k] : m.trailer_support[k - 2];
        r.wheel[k] = dBodyCreate(m.world);
        dMass wm;
        dMassSetCylinderTotal(&wm, k < 2 ? rp.wheel_mass : rp.wheel_mass / 2, 2, sp.radius, 0.03);
        dBodySetMass(r.wheel[k], &wm);
        dVector3 at;
        dBodyGetRelPointPos(parent, sp.x, sp.y, sp.z, at);
        dBodySetPosition(r.wheel[k], at[0], at[1], at[2]);
        dBodySetRotation(r.wheel[k], dBodyGetRotation(parent));
        r.axle[k] = dJointCreateHinge(m.world, nullptr);
        dJointAttach(r.axle[k], parent, r.wheel[k]);
        dJointSetHingeAnchor(r.axle[k], at[0], at[1], at[2]);
        dVector3 axis;
        dBodyVectorToWorld(parent, 0, -1, 0, axis);  // positive rate rolls the robot forward
        dJointSetHingeAxis(r.axle[k], axis[0], axis[1], axis[2]);
        if (k < 2) dJointSetHingeParam(r.axle[k], dParamFMax, rp.wheel_max_torque);
      }
    }
  }
  // Spread the initial robots so that none overlap (callers place them properly).
  for (int i = 0; i < n_robots; ++i)
    place_robot(i, Pose2{-3.5 + 1.0 * (i % 8), (i < config_.robots_per_team ? -1.0 : 1.0), 0});
}

World::~World() {
  Impl& m = *impl_;
  dJointGroupDestroy(m.contacts);
  dGeomDestroy(m.ground);
  dSpaceDestroy(m.space);  // destroys the geoms it holds (cleanup mode is on by default)
  dWorldDestroy(m.world);
  release_ode();
}

void World::place_robot(int robot, Pose2 pose) {
  Impl& m = *impl_;
  RobotBodies& r = m.robots.at(static_cast<std::size_t>(robot));
  const RobotParams& rp = config_.robot;
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  dMatrix3 rot;
  dRFromAxisAndAngle(rot, 0, 0, 1, pose.theta);
  // Body origin sits axle_ahead behind the axle centre.
  dBodySetPosition(r.drive, pose.x - c * m.axle_ahead, pose.y - s * m.axle_ahead,
                   rp.wheel_radius + config_.physics.contact_surface_layer);
  dBodySetRotation(r.drive, rot);
  dBodySetLinearVel(r.drive, 0, 0, 0);
  dBodySetAngularVel(r.drive, 0, 0, 0);
  if (r.trailer) {
    dBodySetPosition(r.trailer, pose.x - c * m.trailer_com_behind, pose.y - s * m.trailer_com_behind,
                     m.trailer_origin_z + config_.physics.contact_surface_layer);
    dBodySetRotation(r.trailer, rot);
    dBodySetLinearVel(r.trailer, 0, 0, 0);
    dBodySetAngularVel(r.trailer, 0, 0, 0);
  }
  r.act_left = r.act_right = 0;
  r.cmd_left = r.cmd_right = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    if (!r.wheel[k]) continue;
    dBodyID parent = k < 2 ? r.drive : r.trailer;
    const SupportPoint& sp = k < 2 ? m.drive_support[k] : m.trailer_support[k - 2];
    dVector3 at;
    dBodyGetRelPointPos(parent, sp.x, sp.y, sp.z, at);
    dBodySetPosition(r.wheel[k], at[0], at[1], at[2]);
    dBodySetRotation(r.wheel[k], rot);
    dBodySetLinearVel(r.wheel[k], 0, 0, 0);
    dBodySetAngularVel(r.wheel[k], 0, 0, 0);
  }
}

void World::place_ball(double x, double y, double vx, double vy, double vz) {
  Impl& m = *impl_;
  dBodySetPosition(m.ball, x, y, config_.ball.radius + config_.physics.contact_surface_layer);
  const dQuaternion identity = {1, 0, 0, 0};
  dBodySetQuaternion(m.ball, identity);
  dBodySetLinearVel(m.ball, vx, vy, vz);
  // Rolling without slipping for a horizontal velocity: w = z x v / r.
  const double r = config_.ball.radius;
  dBodySetAngularVel(m.ball, -vy / r, vx / r, 0);
}

void World::set_wheel_command(int robot, double left, double right) {
  RobotBodies& r = impl_->robots.at(static_cast<std::size_t>(robot));
  const double vmax = config_.robot.max_wheel_speed;
  auto clamp = [vmax](double v) { return std::isfinite(v) ? std::clamp(v, -vmax, vmax) : 0.0; };
  r.cmd_left = clamp(left);
  r.cmd_right = clamp(right);
}

void World::freeze_robot(int robot) {
  RobotBodies& r = impl_->robots.at(static_cast<std::size_t>(robot));
  r.cmd_left = r.cmd_right = r.act_left = r.act_right = 0;
  for (dBodyID wb : r.wheel)
    if (wb) {
      dBodySetLinearVel(wb, 0, 0, 0);
      dBodySetAngularVel(wb, 0, 0, 0);
    }
  dBodySetLinearVel(r.drive, 0, 0, 0);
  dBodySetAngularVel(r.drive, 0, 0, 0);
  if (r.trailer) {
    dBodySetLinearVel(r.trailer, 0, 0, 0);
    dBodySetAngularVel(r.trailer, 0, 0, 0);
  }
}

double World::time() const { return static_cast<double>(stats_.steps) * config_.physics.step; }

TimeUs World::time_us() const {
  return static_cast<TimeUs>(std::llround(static_cast<double>(stats_.steps) * config_.physics.step * 1e6));
}

void World::step() {
  Impl& m = *impl_;
  const double dt = config_.physics.step;
  const double dv = config_.robot.max_wheel_accel * dt;
  for (RobotBodies& r : m.robots) {
    r.act_left += std::clamp(r.cmd_left - r.act_left, -dv, dv);
    r.act_right += std::clamp(r.cmd_right - r.act_right, -dv, dv);
    if (r.axle[0]) {
      dJointSetHingeParam(r.axle[0], dParamVel, r.act_left / config_.robot.wheel_radius);
      dJointSetHingeParam(r.axle[1], dParamVel, r.act_right / config_.robot.wheel_radius);
    }
  }
  std::fill(m.pair_contact.begin(), m.pair_contact.end(), std::uint8_t{0});
  std::fill(m.bumped.begin(), m.bumped.end(), std::uint8_t{0});
  const bool prof = config_.profile;
  using clock = std::chrono::steady_clock;
  auto lap = [prof, t = prof ? clock::now() : clock::time_point{}](std::uint64_t& into) mutable {
    if (!prof) return;
    const auto now = clock::now();
    into += static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(now - t).count());
    t = now;
  };
  dSpaceCollide(m.space, &m, &Impl::near_callback);
  lap(stats_.collide_ns);
  m.ground_contacts();
  lap(stats_.ground_ns);
  const unsigned long saved = dRandGetSeed();
  dRandSetSeed(m.ode_seed);
  dWorldQuickStep(m.world, dt);
  m.ode_seed = dRandGetSeed();
  dRandSetSeed(saved);
  dJointGroupEmpty(m.contacts);
  lap(stats_.solve_ns);
  ++stats_.steps;
  check_integrity();
  lap(stats_.check_ns);
}

void World::check_integrity() {
  Impl& m = *impl_;
  ball_out_now_ = false;
  nan_now_ = false;
  flipped_now_.clear();
  auto finite_body = [](dBodyID b) {
    const dReal* p = dBodyGetPosition(b);
    const dReal* v = dBodyGetLinearVel(b);
    const dReal* w = dBodyGetAngularVel(b);
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(p[k]) || !std::isfinite(v[k]) || !std::isfinite(w[k])) return false;
    return true;
  };
  bool finite = finite_body(m.ball);
  for (const RobotBodies& r : m.robots) {
    finite = finite && finite_body(r.drive) && (!r.trailer || finite_body(r.trailer));
    for (dBodyID wb : r.wheel) finite = finite && (!wb || finite_body(wb));
  }
  if (!finite) {
    ++integrity_.nan;
    nan_now_ = true;
    // Put everything at rest where it was last known to be sane: the spread-out start layout.
    for (int i = 0; i < robot_count(); ++i)
      place_robot(i, Pose2{-3.5 + 1.0 * (i % 8), (i < config_.robots_per_team ? -1.0 : 1.0), 0});
    place_ball(0, 0);
    return;
  }
  const FieldParams& f = config_.field;
  const dReal* bp = dBodyGetPosition(m.ball);
  const double ax = std::abs(bp[0]), ay = std::abs(bp[1]);
  const bool in_field = ax <= f.half_length() && ay <= f.half_width();
  const bool in_goal = ax <= f.half_length() + f.goal_depth && ay <= f.goal_width / 2;
  const bool out = (!in_field && !in_goal) || bp[2] < -0.02;
  if (out && !ball_was_out_) {
    ++integrity_.ball_out;
    ball_out_now_ = true;
  }
  ball_was_out_ = out;
  const RobotParams& rp = config_.robot;
  for (int i = 0; i < robot_count(); ++i) {
    RobotBodies& r = m.robots[static_cast<std::size_t>(i)];
    const dReal* rot = dBodyGetRotation(r.drive);
    const bool flipped = rot[10] < 0.5;  // up axis more than 60 degrees from vertical
    if (flipped && !r.flipped) {
      ++integrity_.flipped;
      flipped_now_.push_back(i);
    }
    r.flipped = flipped;
    if (r.hitch) {
      dVector3 a1, a2;
      dJointGetHingeAnchor(r.hitch, a1);
      dJointGetHingeAnchor2(r.hitch, a2);
      stats_.max_hitch_gap = std::max(stats_.max_hitch_gap, std::hypot(a1[0] - a2[0], a1[1] - a2[1], a1[2] - a2[2]));
      const double a = dJointGetHingeAngle(r.hitch);
      const bool past = std::abs(a) > rp.hitch_stop + rp.hitch_stop_tolerance;
      if (past && !r.past_stop) ++integrity_.hitch_past_stop;
      r.past_stop = past;
    }
  }
}

RobotState World::robot(int robot) const {
  const Impl& m = *impl_;
  const RobotBodies& r = m.robots.at(static_cast<std::size_t>(robot));
  RobotState s;
  dVector3 axle;
  dBodyGetRelPointPos(r.drive, m.axle_ahead, 0, 0, axle);
  const dReal* rot = dBodyGetRotation(r.drive);
  s.pose = {axle[0], axle[1], std::atan2(rot[4], rot[0])};
  s.up_z = rot[10];
  s.z = dBodyGetPosition(r.drive)[2];
  const dReal* v = dBodyGetLinearVel(r.drive);
  const dReal* w = dBodyGetAngularVel(r.drive);
  const double c = std::cos(s.pose.theta), sn = std::sin(s.pose.theta);
  // Velocity of the axle centre: v + w x r.
  const double rx = axle[0] - dBodyGetPosition(r.drive)[0], ry = axle[1] - dBodyGetPosition(r.drive)[1];
  const double vx = v[0] - w[2] * ry, vy = v[1] + w[2] * rx;
  s.speed = vx * c + vy * sn;
  s.yaw_rate = w[2];
  // Encoders. Contact wheels: the wheel rolls without slipping and the motor gives way when the
  // force it needs is over its limit, so a wheel turns as fast as its ground point moves along the
  // heading (a stalled robot's encoders stop too). Sideways skid is not seen by any encoder.
  {
    const RobotParams& rp = config_.robot;
    const double half = rp.wheel_track / 2;
    // Ground points of the wheels: the axle centre -/+ half the track along the left normal.
    const double lx = -sn * half, ly = c * half;
    const double vlx = vx - w[2] * ly, vly = vy + w[2] * lx;    // left: axle + (lx, ly)
    const double vrx = vx + w[2] * ly, vry = vy - w[2] * lx;    // right: axle - (lx, ly)
    s.wheel_left = vlx * c + vly * sn;
    s.wheel_right = vrx * c + vry * sn;
  }
  if (r.axle[0]) {  // encoders: the wheels' turning relative to the drive unit
    s.wheel_left = dJointGetHingeAngleRate(r.axle[0]) * config_.robot.wheel_radius;
    s.wheel_right = dJointGetHingeAngleRate(r.axle[1]) * config_.robot.wheel_radius;
  }
  if (r.trailer) {
    const dReal* tr = dBodyGetRotation(r.trailer);
    s.trailer = {axle[0], axle[1], std::atan2(tr[4], tr[0])};
    s.hitch_angle = wrap_angle(s.trailer.theta - s.pose.theta);
  } else {
    s.trailer = s.pose;
  }
  return s;
}

BallState World::ball() const {
  const dReal* p = dBodyGetPosition(impl_->ball);
  const dReal* v = dBodyGetLinearVel(impl_->ball);
  return {p[0], p[1], p[2], v[0], v[1], v[2]};
}

bool World::ball_in_scoop(int robot, double margin) const {
  const RobotState s = this->robot(robot);
  const BallState b = ball();
  const RobotParams& rp = config_.robot;
  const double dx = b.x - s.pose.x, dy = b.y - s.pose.y;
  const double c = std::cos(s.pose.theta), sn = std::sin(s.pose.theta);
  const double fx = dx * c + dy * sn, fy = -dx * sn + dy * c;
  const double front = rp.drive_length / 2;
  const double r = config_.ball.radius;
  return fx >= front && fx <= front + r + margin &&
         std::abs(fy) <= std::max(0.0, rp.scoop_inner_width / 2 - r) + margin && b.z < 2 * r;
}

bool World::pair_contact(int a, int b) const {
  const auto n = static_cast<std::size_t>(robot_count());
  if (a < 0 || b < 0 || static_cast<std::size_t>(a) >= n || static_cast<std::size_t>(b) >= n) return false;
  return impl_->pair_contact[static_cast<std::size_t>(a) * n + static_cast<std::size_t>(b)] != 0;
}

bool World::bumped(int robot) const {
  return impl_->bumped.at(static_cast<std::size_t>(robot)) != 0;
}

std::uint64_t World::state_hash() const {
  const Impl& m = *impl_;
  std::vector<double> v;
  v.reserve(16 + m.robots.size() * 32);
  auto body = [&v](dBodyID b) {
    const dReal* p = dBodyGetPosition(b);
    const dReal* q = dBodyGetQuaternion(b);
    const dReal* l = dBodyGetLinearVel(b);
    const dReal* a = dBodyGetAngularVel(b);
    v.insert(v.end(), {p[0], p[1], p[2], q[0], q[1], q[2], q[3], l[0], l[1], l[2], a[0], a[1], a[2]});
  };
  body(m.ball);
  for (const RobotBodies& r : m.robots) {
    body(r.drive);
    if (r.trailer) body(r.trailer);
    for (dBodyID wb : r.wheel)
      if (wb) body(wb);
    v.push_back(r.act_left);
    v.push_back(r.act_right);
  }
  v.push_back(static_cast<double>(stats_.steps));
  return stable_hash(reinterpret_cast<const std::uint8_t*>(v.data()), v.size() * sizeof(double));
}

}  // namespace roleswap::sim
