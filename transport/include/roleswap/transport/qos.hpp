// The QoS of every roleswap topic, in one place (the reasons are in docs/transport.md, "QoS").
#pragma once

#include "roleswap/transport/dds.hpp"

namespace roleswap::transport::qos {

/// Liveliness of protocol writers: automatic, 1 s lease. A teammate whose process died or hung is
/// seen "not alive" about a second later (the default participant lease would take ten), and a
/// robot logs and reports it (docs/transport.md, "Liveliness"). Short enough to matter on a
/// RoboCup field, long enough not to flag a robot whose process is only descheduled for a while.
inline constexpr dds_duration_t kLivelinessLease = DDS_MSECS(1000);

/// Protocol: best-effort. The protocol already recovers from loss with its own timeouts and
/// resends; DDS reliability would add head-of-line blocking (a lost sample holds back every later
/// sample of the writer, for every receiver) and retransmit messages the protocol has moved past.
/// Keep-last: a robot takes everything on each wake-up; the depth absorbs a burst of replies.
inline dds::Qos protocol_writer() {
  dds::Qos q;
  q.best_effort().volatile_().keep_last(1).ignore_own_participant().liveliness_automatic(kLivelinessLease);
  return q;
}
inline dds::Qos protocol_reader() {
  dds::Qos q;
  q.best_effort().volatile_().keep_last(64).ignore_own_participant().liveliness_automatic(kLivelinessLease);
  return q;
}

/// Role announcements: reliable and transient-local, keyed by robot. Observers (the monitor,
/// teammates starting up) must see every change, and one that joins late gets each robot's
/// latest announcements from the writer's history.
inline dds::Qos role_writer() {
  dds::Qos q;
  q.reliable().transient_local().keep_last(8);
  return q;
}
inline dds::Qos role_reader() {
  dds::Qos q;
  q.reliable().transient_local().keep_last(64);
  return q;
}

/// Position (Fig. 3): periodic, only the latest matters: best-effort, keep-last 1 per robot.
inline dds::Qos position_writer() {
  dds::Qos q;
  q.best_effort().volatile_().keep_last(1);
  return q;
}
inline dds::Qos position_reader() { return position_writer(); }

/// Have-ball: a claim that holds until withdrawn, so a late joiner must see it: reliable,
/// transient-local, keep-last 1 per robot.
inline dds::Qos have_ball_writer() {
  dds::Qos q;
  q.reliable().transient_local().keep_last(1);
  return q;
}
inline dds::Qos have_ball_reader() { return have_ball_writer(); }

/// Goalie leaving/entering: events the halfback acts on, so reliable; keep-last 4 per robot.
inline dds::Qos goalie_writer() {
  dds::Qos q;
  q.reliable().volatile_().keep_last(4);
  return q;
}
inline dds::Qos goalie_reader() { return goalie_writer(); }

/// The benchmark's ping-pong uses the protocol's QoS so that it measures the same path.
inline dds::Qos ping_writer() { return protocol_writer(); }
inline dds::Qos ping_reader() { return protocol_reader(); }

}  // namespace roleswap::transport::qos
