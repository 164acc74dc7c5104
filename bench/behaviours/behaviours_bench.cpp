// One controller step, and one step of a whole 4-robot team, in a mid-game situation: every robot
// sees the ball, hears its three teammates' position messages and one have-ball message each step.
//   build/bench/behaviours/roleswap-bench-behaviours
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>

#include "roleswap/behaviours/controller.hpp"

using namespace roleswap;
using namespace roleswap::behaviours;

namespace {

struct Team {
  BehaviourParams params;
  std::array<RobotController, 4> robots;
  std::array<Pose, 4> poses = {Pose{Vec2(-4.2, 0.0), 0.0}, Pose{Vec2(-2.0, 1.0), 0.2},
                               Pose{Vec2(-0.5, -1.0), 0.4}, Pose{Vec2(1.5, 0.5), 3.0}};
  std::array<CoordinationMessage, 16> inbox{};
  std::size_t inbox_size = 0;
  Vec2 ball{0.3, 0.2};
  TimeUs now = 1'000'000;

  explicit Team(PolicyKind policy)
      : params(with_policy(policy)),
        robots{RobotController(params, 0, 11), RobotController(params, 1, 12), RobotController(params, 2, 13),
               RobotController(params, 3, 14)} {}
  static BehaviourParams with_policy(PolicyKind k) {
    BehaviourParams p;
    p.policy.kind = k;
    return p;
  }
  Perception perception(RobotId r) const {
    Perception p;
    p.pose = poses[r];
    const Vec2 ego = to_ego(poses[r], ball);
    p.ball.visible = true;
    p.ball.range = ego.norm();
    p.ball.bearing = std::atan2(ego.y(), ego.x());
    return p;
  }
  /// Inbox for robot r: position messages of the others, and one have-ball.
  std::size_t fill_inbox(RobotId r) {
    std::size_t n = 0;
    for (RobotId o = 0; o < 4; ++o)
      if (o != r) inbox[n++] = PositionMessage{now, o, poses[o].position, poses[o].heading, o};
    inbox[n++] = HaveBallMessage{now, static_cast<RobotId>((r + 1) % 4), true, static_cast<RoleId>((r + 1) % 4)};
    return n;
  }
};

void BM_ControllerStep(benchmark::State& state) {
  Team team(static_cast<PolicyKind>(state.range(0)));
  RobotId r = 0;
  for (auto _ : state) {
    const std::size_t n = team.fill_inbox(r);
    team.now += 12'500;  // 4 robots at 20 Hz
    ControlOutput out = team.robots[r].step(team.perception(r), r, std::span<const CoordinationMessage>(team.inbox.data(), n), team.now);
    benchmark::DoNotOptimize(out);
    r = static_cast<RobotId>((r + 1) % 4);
  }
  state.SetLabel(team.robots[0].policy() ? std::string(team.robots[0].policy()->name()) : "none");
}
BENCHMARK(BM_ControllerStep)->Arg(0)->Arg(1)->Arg(2)->Arg(3);

void BM_TeamStep(benchmark::State& state) {
  Team team(static_cast<PolicyKind>(state.range(0)));
  for (auto _ : state) {
    team.now += 50'000;
    for (RobotId r = 0; r < 4; ++r) {
      const std::size_t n = team.fill_inbox(r);
      ControlOutput out = team.robots[r].step(team.perception(r), r, std::span<const CoordinationMessage>(team.inbox.data(), n), team.now);
      benchmark::DoNotOptimize(out);
    }
  }
  state.SetLabel(team.robots[0].policy() ? std::string(team.robots[0].policy()->name()) : "none");
}
BENCHMARK(BM_TeamStep)->Arg(1)->Arg(3);

}  // namespace

BENCHMARK_MAIN();
