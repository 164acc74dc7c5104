#include "roleswap/transport/coordination.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "roleswap/transport/names.hpp"
#include "roleswap/transport/qos.hpp"

namespace roleswap::transport {

const char* to_string(CoordinationError e) {
  switch (e) {
    case CoordinationError::ok: return "ok";
    case CoordinationError::wrong_team: return "wrong-team";
    case CoordinationError::unknown_robot: return "unknown-robot";
    case CoordinationError::not_finite: return "not-finite";
    case CoordinationError::out_of_range: return "out-of-range";
    case CoordinationError::role_out_of_range: return "role-out-of-range";
    case CoordinationError::bad_enum: return "bad-enum";
  }
  return "?";
}

namespace {
template <class S>
CoordinationError check_sender(const S& s, const TeamConfig& cfg) {
  if (s.team != cfg.team_id) return CoordinationError::wrong_team;
  if (s.robot >= cfg.robots) return CoordinationError::unknown_robot;
  return CoordinationError::ok;
}
CoordinationError check_vector(const roleswap_dds_FieldVector& v) {
  for (float f : {v.x, v.y, v.r, v.theta})
    if (!std::isfinite(f)) return CoordinationError::not_finite;
  constexpr float kFar = 1000.0f, kTurn = 6.2832f;
  if (std::fabs(v.x) > kFar || std::fabs(v.y) > kFar || v.r < 0.0f || v.r > kFar || std::fabs(v.theta) > kTurn)
    return CoordinationError::out_of_range;
  return CoordinationError::ok;
}
}  // namespace

CoordinationError check(const PositionSample& s, const TeamConfig& cfg) {
  if (auto e = check_sender(s, cfg); e != CoordinationError::ok) return e;
  if (auto e = check_vector(s.location); e != CoordinationError::ok) return e;
  return check_vector(s.heading);
}

CoordinationError check(const HaveBallSample& s, const TeamConfig& cfg) {
  if (auto e = check_sender(s, cfg); e != CoordinationError::ok) return e;
  if (s.role != kNoRole && s.role >= cfg.roles) return CoordinationError::role_out_of_range;
  return CoordinationError::ok;
}

CoordinationError check(const GoalieSample& s, const TeamConfig& cfg) {
  if (auto e = check_sender(s, cfg); e != CoordinationError::ok) return e;
  // Read the enumerations as the 32-bit integers they are on the wire: a C++ load of an
  // out-of-range enumerator value is undefined behaviour.
  std::int32_t behaviour = 0, side = 0;
  static_assert(sizeof(s.behaviour) == sizeof behaviour && sizeof(s.side) == sizeof side);
  std::memcpy(&behaviour, &s.behaviour, sizeof behaviour);
  std::memcpy(&side, &s.side, sizeof side);
  if (behaviour < roleswap_dds_GOALIE_LEAVING || behaviour > roleswap_dds_GOALIE_ENTERING ||
      side < roleswap_dds_SIDE_LEFT || side > roleswap_dds_SIDE_RIGHT)
    return CoordinationError::bad_enum;
  return CoordinationError::ok;
}

Coordination::Coordination(const dds::Participant& p, const TeamConfig& cfg, RobotId self) : cfg_(cfg), self_(self) {
  const std::string partition = team_partition(cfg.team_id);
  publisher_ = dds::make_publisher(p, dds::Qos().partition(partition));
  subscriber_ = dds::make_subscriber(p, dds::Qos().partition(partition));
  position_topic_ = dds::make_topic(p, roleswap_dds_Position_desc, kPositionTopic);
  have_ball_topic_ = dds::make_topic(p, roleswap_dds_HaveBall_desc, kHaveBallTopic);
  goalie_topic_ = dds::make_topic(p, roleswap_dds_Goalie_desc, kGoalieTopic);
  position_writer_ = dds::make_writer(publisher_, position_topic_, qos::position_writer());
  have_ball_writer_ = dds::make_writer(publisher_, have_ball_topic_, qos::have_ball_writer());
  goalie_writer_ = dds::make_writer(publisher_, goalie_topic_, qos::goalie_writer());
  auto own = [](dds::Qos q) {
    q.ignore_own_participant();
    return q;
  };
  position_reader_ = dds::make_reader(subscriber_, position_topic_, own(qos::position_reader()));
  have_ball_reader_ = dds::make_reader(subscriber_, have_ball_topic_, own(qos::have_ball_reader()));
  goalie_reader_ = dds::make_reader(subscriber_, goalie_topic_, own(qos::goalie_reader()));
}

void Coordination::publish(PositionSample s) {
  s.team = cfg_.team_id;
  s.robot = self_;
  dds::check(dds_write(position_writer_.get(), &s), "dds_write(position)");
}
void Coordination::publish(HaveBallSample s) {
  s.team = cfg_.team_id;
  s.robot = self_;
  dds::check(dds_write(have_ball_writer_.get(), &s), "dds_write(have-ball)");
}
void Coordination::publish(GoalieSample s) {
  s.team = cfg_.team_id;
  s.robot = self_;
  dds::check(dds_write(goalie_writer_.get(), &s), "dds_write(goalie)");
}

template <class T>
std::vector<T> Coordination::take(const dds::Entity& reader) {
  std::vector<T> out;
  for (;;) {
    dds::Taken<T> batch(reader.get());
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!batch.valid(i)) continue;
      const CoordinationError e = check(batch[i], cfg_);
      if (e != CoordinationError::ok)
        ++rejected_[to_string(e)];
      else
        out.push_back(batch[i]);
    }
    if (batch.size() < 64) return out;
  }
}

std::vector<PositionSample> Coordination::take_positions() { return take<PositionSample>(position_reader_); }
std::vector<HaveBallSample> Coordination::take_have_ball() { return take<HaveBallSample>(have_ball_reader_); }
std::vector<GoalieSample> Coordination::take_goalie() { return take<GoalieSample>(goalie_reader_); }

std::uint32_t Coordination::matched_readers() const {
  return std::min({dds::publication_matched(position_writer_), dds::publication_matched(have_ball_writer_),
                   dds::publication_matched(goalie_writer_)});
}

}  // namespace roleswap::transport
