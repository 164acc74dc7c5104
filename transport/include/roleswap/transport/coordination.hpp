// The paper's coordination messages (Fig. 3) on DDS: position, have-ball and goalie. Every
// received sample is validated (team, robot, ranges, finite numbers); refusals are counted by reason.
#pragma once

#include <cstdint>
#include <vector>

#include "roleswap/config.hpp"
#include "roleswap/transport/codec.hpp"
#include "roleswap/transport/dds.hpp"
#include "roleswap_msgs.h"

namespace roleswap::transport {

using PositionSample = roleswap_dds_Position;
using HaveBallSample = roleswap_dds_HaveBall;
using GoalieSample = roleswap_dds_Goalie;

enum class CoordinationError : std::uint8_t {
  ok = 0,
  wrong_team,
  unknown_robot,
  not_finite,        ///< NaN or infinite coordinate
  out_of_range,      ///< a coordinate beyond any field (|x|, |y|, r > 1 km, |theta| > 2 pi)
  role_out_of_range,
  bad_enum,          ///< goalie behaviour or side outside the IDL enumeration
};
const char* to_string(CoordinationError e);

CoordinationError check(const PositionSample& s, const TeamConfig& cfg);
CoordinationError check(const HaveBallSample& s, const TeamConfig& cfg);
CoordinationError check(const GoalieSample& s, const TeamConfig& cfg);

/// Writers and readers of the three coordination topics for one robot, in the team's partition.
class Coordination {
 public:
  Coordination(const dds::Participant& participant, const TeamConfig& cfg, RobotId self);
  /// Publish as this robot (team and robot fields are filled in).
  void publish(PositionSample s);
  void publish(HaveBallSample s);
  void publish(GoalieSample s);
  /// Take every valid sample received since the last call (invalid ones are counted, not returned).
  std::vector<PositionSample> take_positions();
  std::vector<HaveBallSample> take_have_ball();
  std::vector<GoalieSample> take_goalie();
  const ReasonCounts& rejected() const { return rejected_; }
  /// Readers, to attach read conditions to a waitset.
  dds_entity_t position_reader() const { return position_reader_.get(); }
  dds_entity_t have_ball_reader() const { return have_ball_reader_.get(); }
  dds_entity_t goalie_reader() const { return goalie_reader_.get(); }
  /// Matched remote readers of each writer (start-up checks).
  std::uint32_t matched_readers() const;

 private:
  template <class T>
  std::vector<T> take(const dds::Entity& reader);

  TeamConfig cfg_;
  RobotId self_;
  ReasonCounts rejected_;
  dds::Entity publisher_, subscriber_;
  dds::Entity position_topic_, have_ball_topic_, goalie_topic_;
  dds::Entity position_writer_, have_ball_writer_, goalie_writer_;
  dds::Entity position_reader_, have_ball_reader_, goalie_reader_;
};

}  // namespace roleswap::transport
