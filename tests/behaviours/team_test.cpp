// The whole team: four controllers driving unicycle robots around a crude ball, with role swaps
// carried out by the real protocol core (roleswap::Node). Deterministic (fixed seeds).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <deque>
#include <string>
#include <vector>

#include "roleswap/node.hpp"
#include "scene.hpp"

using namespace roleswap;
using namespace roleswap::behaviours;
using namespace roleswap::behaviours::testing;

namespace {

/// Four nodes of the hardened protocol; messages are delivered at once until the network is quiet.
struct Protocol {
  TeamConfig cfg = soccer_team_config(4);
  std::vector<Node> nodes;
  Protocol() {
    for (RobotId r = 0; r < 4; ++r) nodes.emplace_back(cfg, r, 99 + r);
  }
  void deliver(std::deque<Message>& q, TimeUs now) {
    while (!q.empty()) {
      const Message m = q.front();
      q.pop_front();
      for (RobotId r = 0; r < 4; ++r) {
        if (r == m.from || (m.to != kNoRobot && m.to != r)) continue;
        Output out;
        nodes[r].receive(m, now, out);
        for (const Message& x : out.messages) q.push_back(x);
      }
    }
  }
  bool initiate(RobotId r, const Assignment& a, TimeUs now) {
    Output out;
    if (nodes[r].initiate(a, now, out) != Reject::none) return false;
    std::deque<Message> q(out.messages.begin(), out.messages.end());
    deliver(q, now);
    return true;
  }
  void tick(TimeUs now) {
    std::deque<Message> q;
    for (auto& n : nodes) {
      Output out;
      n.tick(now, out);
      for (const Message& x : out.messages) q.push_back(x);
    }
    deliver(q, now);
  }
  Assignment roles() const {
    Assignment a;
    for (RobotId r = 0; r < 4; ++r) a[r] = nodes[r].role();
    return a;
  }
};

/// Robots on unicycle kinematics inside the walls, a ball that sits in a robot's scoop when it is
/// just in front of it and is otherwise knocked away by bodies and slowed by friction.
struct Game {
  BehaviourParams params;
  std::vector<RobotController> robots;
  std::array<Pose, 4> poses;
  Vec2 ball{0.0, 0.0}, ball_velocity{0.0, 0.0};
  std::array<bool, 4> scoop{};
  std::vector<CoordinationMessage> air;  // sent last step, delivered this step
  TimeUs now = 1'000'000;

  explicit Game(PolicyKind policy) {
    params.policy.kind = policy;
    for (RobotId r = 0; r < 4; ++r) robots.emplace_back(params, r, 500 + r);
    poses = {Pose{Vec2(-4.2, 0.0), 0.0}, Pose{Vec2(-2.2, -1.2), 0.0}, Pose{Vec2(-1.0, 1.2), 0.0},
             Pose{Vec2(-0.6, -0.4), 0.0}};
  }
  Perception perceive(RobotId r) const {
    if (scoop[r]) return seeing_ball(poses[r].position, poses[r].heading, ball, true);
    const Vec2 ego = to_ego(poses[r], ball);
    if (std::fabs(std::atan2(ego.y(), ego.x())) < 1.4) return seeing_ball(poses[r].position, poses[r].heading, ball);
    return perception_at(poses[r].position, poses[r].heading);  // behind it: not seen
  }
  /// One 50 ms step; returns the outputs.
  std::array<ControlOutput, 4> step(const Assignment& roles) {
    now += 50'000;
    std::array<ControlOutput, 4> out;
    std::vector<CoordinationMessage> sent;
    for (RobotId r = 0; r < 4; ++r) {
      std::vector<CoordinationMessage> inbox;
      for (const auto& m : air)
        if (sender(m) != r) inbox.push_back(m);
      out[r] = robots[r].step(perceive(r), roles[r], inbox, now);
      for (const auto& m : out[r].messages) sent.push_back(m);
    }
    air = sent;
    const double dt = 0.05;
    const Field f(params.field);
    for (RobotId r = 0; r < 4; ++r) {
      integrate(poses[r], out[r].drive, dt);
      poses[r].position = Rect{-4.7, 4.7, -2.3, 2.3}.clamp(poses[r].position);  // walls
    }
    // Ball: in the scoop of the first robot it sits just in front of, else knocked and rolling.
    int holder = -1;
    for (RobotId r = 0; r < 4 && holder < 0; ++r) {
      const Vec2 ego = to_ego(poses[r], ball);
      if (ego.x() > 0.15 && ego.x() < 0.45 && std::fabs(ego.y()) < 0.12) holder = r;
    }
    scoop = {};
    if (holder >= 0) {
      scoop[static_cast<std::size_t>(holder)] = true;
      ball = to_world(poses[static_cast<std::size_t>(holder)], Vec2(0.3, to_ego(poses[static_cast<std::size_t>(holder)], ball).y()));
      ball_velocity = Vec2::Zero();
    } else {
      for (RobotId r = 0; r < 4; ++r) {
        const Vec2 d = ball - poses[r].position;
        if (d.norm() < 0.35 && d.norm() > 1e-6) ball_velocity = d.normalized() * 0.8;
      }
      ball += dt * ball_velocity;
      ball_velocity *= 0.9;
      ball = Rect{-4.6, 4.6, -2.4, 2.4}.clamp(ball);
    }
    return out;
  }
};

double role_top_speed(const SpeedParams& s, RoleId role) {
  auto top = [](const RoleSpeeds& r) { return std::max({r.travel, r.acquire, r.dribble}); };
  if (role == role::goalie) return top(s.goalie);
  if (role == role::halfback || role == role::floater) return std::max(top(s.halfback), top(s.forward));
  if (role == role::forward) return top(s.forward);
  return s.neutral;
}

}  // namespace

TEST(Team, AMinuteOfPlayRespectsSpeedsAndResolvesClaimConflictsQuickly) {
  Game g(PolicyKind::none);
  const Assignment roles = TeamConfig::identity_assignment(4);
  int conflict_run = 0, longest_conflict = 0, claimed_steps = 0;
  std::array<int, 4> claims_by_robot{};
  for (int i = 0; i < 1200; ++i) {
    const auto out = g.step(roles);
    int claimants = 0;
    for (RobotId r = 0; r < 4; ++r) {
      ASSERT_TRUE(std::isfinite(out[r].drive.left) && std::isfinite(out[r].drive.right));
      ASSERT_LE(std::fabs(out[r].drive.left), g.params.drive.top_speed + 1e-9);
      ASSERT_LE(std::fabs(out[r].drive.right), g.params.drive.top_speed + 1e-9);
      ASSERT_LE(out[r].drive.speed, role_top_speed(g.params.speeds, r) + 1e-9) << "robot " << int(r);
      if (out[r].claims_ball) {
        ++claimants;
        ++claims_by_robot[r];
      }
    }
    if (claimants > 0) ++claimed_steps;
    conflict_run = claimants > 1 ? conflict_run + 1 : 0;
    longest_conflict = std::max(longest_conflict, conflict_run);
  }
  RecordProperty("claimed_steps", claimed_steps);
  RecordProperty("longest_conflict", longest_conflict);
  for (RobotId r = 0; r < 4; ++r) RecordProperty("claims_robot_" + std::to_string(r), claims_by_robot[r]);
  EXPECT_GT(claimed_steps, 0);       // someone went for the ball
  EXPECT_LE(longest_conflict, 2);    // two claimants never last past one message delay
}

TEST(Team, TheCaseBasedSwapRunsThroughTheProtocolAndTheRobotsPlayTheirNewRoles) {
  Game g(PolicyKind::case_based);
  Protocol proto;
  // The halfback won the ball in our half and dribbled it up to their goal; the others are placed.
  g.poses = {Pose{Vec2(-4.2, 0.0), 0.0}, Pose{Vec2(-0.5, 0.3), 0.0}, Pose{Vec2(-2.0, 1.2), 0.0},
             Pose{Vec2(2.0, -1.2), 0.0}};
  g.ball = Vec2(-0.2, 0.3);
  g.step(proto.roles());
  ASSERT_TRUE(g.scoop[1]);
  g.poses[1] = Pose{Vec2(3.0, 0.3), 0.0};
  g.ball = Vec2(3.3, 0.3);
  g.step(proto.roles());
  ASSERT_EQ(g.robots[1].play_state(), PlayState::dribble);
  // The opposing goalie takes the ball: it is knocked away, out of the scoop.
  g.ball = Vec2(3.9, 1.2);
  std::optional<Assignment> proposal;
  RobotId proposer = kNoRobot;
  for (int i = 0; i < 5 && !proposal; ++i) {
    const auto out = g.step(proto.roles());
    for (RobotId r = 0; r < 4; ++r)
      if (out[r].proposal) {
        proposal = out[r].proposal;
        proposer = r;
      }
  }
  ASSERT_TRUE(proposal.has_value());
  EXPECT_EQ(proposer, 1);  // the halfback initiates
  ASSERT_TRUE(proto.initiate(proposer, *proposal, g.now));
  for (int i = 0; i < 20; ++i) proto.tick(g.now += 50'000);
  const Assignment after = proto.roles();
  EXPECT_EQ(after[0], role::goalie);
  EXPECT_EQ(after[1], role::forward);
  EXPECT_EQ(after[2], role::halfback);
  EXPECT_EQ(after[3], role::floater);
  // The old halfback, close to the ball and their goal, now goes for it as the forward; the old
  // floater, in our half, plays halfback.
  const auto out = g.step(after);
  EXPECT_EQ(out[1].playing_as, role::forward);
  EXPECT_EQ(out[1].state, "acquire");
  EXPECT_EQ(out[2].playing_as, role::halfback);
}
