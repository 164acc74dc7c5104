// Dynamic role assignment decisions (paper VII.B and II): when to propose a new assignment, and
// which. A policy only proposes; the protocol core (roleswap::Node::initiate) carries it out.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string_view>

#include "roleswap/behaviours/field.hpp"
#include "roleswap/behaviours/params.hpp"
#include "roleswap/behaviours/roles.hpp"
#include "roleswap/behaviours/world_model.hpp"
#include "roleswap/types.hpp"

namespace roleswap::behaviours {

/// What one robot knows about its team when deciding.
struct TeamView {
  std::uint8_t team_size = 4;
  RobotId self = 0;
  Assignment roles{};                           ///< kNoRole where unknown or held by nobody
  std::array<bool, kMaxRobots> known{};         ///< position known (self, or fresh position message)
  std::array<Vec2, kMaxRobots> position{};
  bool ball_known = false;
  Vec2 ball = Vec2::Zero();

  /// The robot holding `role` in `roles`, or kNoRobot.
  RobotId holder(RoleId role) const;
  /// Every soccer role is held by exactly one robot whose position is known.
  bool complete() const;
};

/// The view from a world model, with this robot playing `self_role`.
TeamView make_team_view(const WorldModel& w, RoleId self_role);

struct PolicyInput {
  const TeamView& team;
  RoleId self_role = kNoRole;
  /// The ball left this robot's scoop within lost_control_window_us (it lost tight control).
  bool lost_tight_control = false;
  TimeUs now = 0;
};

class SwapPolicy {
 public:
  virtual ~SwapPolicy() = default;
  virtual std::string_view name() const = 0;
  /// A complete assignment to propose now (every soccer role to exactly one robot, the goalie's
  /// robot unchanged), or nothing.
  virtual std::optional<Assignment> propose(const PolicyInput& in) = 0;
};

/// Checks a proposal against the current assignment: complete over the team, every soccer role to
/// exactly one robot, no other role ids, the goalie on the same robot, and a real change.
bool valid_proposal(const Assignment& proposal, const Assignment& current, std::uint8_t team_size);

// ---- the paper's case-based policy (VII.B) -----------------------------------------------------------

/// The paper's rotation: halfback -> forward, forward -> floater, floater -> halfback (goalie and
/// robots without a role unchanged). Nothing if one of the three roles is held by nobody.
std::optional<Assignment> paper_rotation(const Assignment& current);
/// The paper's trigger: this robot is the halfback, it lost tight control of the ball, and it is in
/// the upper half of the offensive zone (with the ball, if known, in the offensive zone).
/// `from`: where the trigger zone starts, as a share of their half (PolicyParams::case_trigger_from).
bool case_based_trigger(const PolicyInput& in, const Field& f, double from = 0.5);

class CaseBasedPolicy final : public SwapPolicy {
 public:
  explicit CaseBasedPolicy(const FieldParams& f, double from = 0.5) : field_(f), from_(from) {}
  std::string_view name() const override { return "case-based"; }
  std::optional<Assignment> propose(const PolicyInput& in) override;

 private:
  Field field_;
  double from_;
};

// ---- shared by the two extra policies ----------------------------------------------------------------

/// Where each role would best be now (index = role id): goalie at its homebase, forward behind the
/// ball facing their goal, floater 1.5 m behind the ball, halfback between our goal and the ball in
/// the defensive zone. Meaningful when the ball is known.
std::array<Vec2, kSoccerRoles> role_positions(const TeamView& t, const Field& f, const SchemaParams& s);

/// For policies that every robot evaluates: the robot that should initiate `proposal` is the
/// lowest-numbered robot whose role it changes (so that robots with the same view do not contend).
bool is_designated_initiator(const Assignment& proposal, const Assignment& current, RobotId self);

// ---- utility-based with hysteresis (CS Freiburg / ART / RMIT, paper II) --------------------------------

/// Utility of a robot at `p` for a role (higher is better; metres-equivalent).
double role_utility(RoleId role, const Vec2& p, const TeamView& t, const Field& f, const SchemaParams& s);

/// Roles are given in priority order (forward, floater, halfback) to the robot with the highest
/// utility, the current holder's utility raised by `utility_hysteresis` (RMIT's bonus); a differing
/// result must persist for `utility_dwell_us` before it is proposed (ART's double threshold in time).
class UtilityPolicy final : public SwapPolicy {
 public:
  UtilityPolicy(const FieldParams& f, const SchemaParams& s, const PolicyParams& p) : field_(f), s_(s), p_(p) {}
  std::string_view name() const override { return "utility"; }
  std::optional<Assignment> propose(const PolicyInput& in) override;
  /// The greedy best assignment for a view, with the hysteresis bonus, ignoring the dwell time.
  Assignment best(const TeamView& t) const;

 private:
  Field field_;
  SchemaParams s_;
  PolicyParams p_;
  bool candidate_valid_ = false;
  Assignment candidate_{};
  TimeUs candidate_since_ = 0;
};

// ---- cost-minimising assignment (Hungarian) -------------------------------------------------------------

/// Minimises the summed distance of the field players to the role positions (the goalie stays);
/// proposes only when that saves more than `cost_margin` metres over the current assignment.
class CostPolicy final : public SwapPolicy {
 public:
  CostPolicy(const FieldParams& f, const SchemaParams& s, const PolicyParams& p) : field_(f), s_(s), p_(p) {}
  std::string_view name() const override { return "cost"; }
  std::optional<Assignment> propose(const PolicyInput& in) override;
  /// The optimal assignment and its cost, and the cost of the current one.
  struct Evaluation {
    Assignment optimal{};
    double optimal_cost = 0.0;
    double current_cost = 0.0;
  };
  std::optional<Evaluation> evaluate(const TeamView& t) const;

 private:
  Field field_;
  SchemaParams s_;
  PolicyParams p_;
};

/// The policy named by params.policy.kind (nullptr for PolicyKind::none).
std::unique_ptr<SwapPolicy> make_policy(const BehaviourParams& p);

}  // namespace roleswap::behaviours
