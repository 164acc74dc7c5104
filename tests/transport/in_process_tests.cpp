// DDS inside one process (loopback configuration, own domain ids test_domain(8..9)): the coordination topics,
// and two robot drivers sharing a process, where Cyclone runs one driver's listener inside the
// other's dds_write (the deadlock trap the driver's try-lock avoids).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "roleswap/transport/coordination.hpp"
#include "roleswap/transport/driver.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/qos.hpp"
#include "roleswap/transport/team.hpp"
#include "test_domain.hpp"

using namespace roleswap;
using namespace roleswap::transport;
using namespace std::chrono_literals;

namespace {

// Waits (generously) for samples to arrive; DDS delivery is asynchronous even in-process.
template <class F>
auto collect(F take, std::size_t want) {
  decltype(take()) all;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (all.size() < want && std::chrono::steady_clock::now() < deadline) {
    auto more = take();
    all.insert(all.end(), more.begin(), more.end());
    if (all.size() < want) std::this_thread::sleep_for(10ms);
  }
  return all;
}

struct Env {
  Env() { setenv("CYCLONEDDS_URI", "file://" ROLESWAP_LOOPBACK_XML, 1); }
};

}  // namespace

TEST(Coordination, MessagesOfFig3ArriveAndForgedOnesAreCounted) {
  Env env;
  const TeamConfig cfg = paper_team(3, 4, Variant::hardened);
  dds::Participant p1(test_domain(8), loopback_config()), p2(test_domain(8), loopback_config()), intruder(test_domain(8), loopback_config());
  Coordination goalie(p1, cfg, 0), halfback(p2, cfg, 1);
  // The intruder writes straight into the team's partition, with fields no robot would send.
  const TeamConfig other = paper_team(9, 16, Variant::hardened);
  Coordination forger(intruder, other, 12);  // another team's id, a robot id outside team 3
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (goalie.matched_readers() < 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(10ms);
  std::this_thread::sleep_for(300ms);

  PositionSample pos{};
  pos.time_us = 1500;
  pos.location = {1.0f, 2.0f, 2.236f, 1.107f};
  pos.heading = {0.0f, 1.0f, 1.0f, 1.571f};
  goalie.publish(pos);
  GoalieSample g{};
  g.time_us = 650;
  g.behaviour = roleswap_dds_GOALIE_LEAVING;
  g.side = roleswap_dds_SIDE_RIGHT;
  goalie.publish(g);
  HaveBallSample hb{};
  hb.time_us = 1800;
  hb.have_ball = true;
  hb.role = 2;
  goalie.publish(hb);

  const auto positions = collect([&] { return halfback.take_positions(); }, 1);
  ASSERT_EQ(positions.size(), 1u);
  EXPECT_EQ(positions[0].robot, 0);
  EXPECT_EQ(positions[0].team, 3);
  EXPECT_FLOAT_EQ(positions[0].location.y, 2.0f);
  const auto goalies = collect([&] { return halfback.take_goalie(); }, 1);
  ASSERT_EQ(goalies.size(), 1u);
  EXPECT_EQ(goalies[0].side, roleswap_dds_SIDE_RIGHT);
  const auto claims = collect([&] { return halfback.take_have_ball(); }, 1);
  ASSERT_EQ(claims.size(), 1u);
  EXPECT_TRUE(claims[0].have_ball);

  // A late joiner still learns the standing have-ball claim (reliable, transient-local).
  dds::Participant p3(test_domain(8), loopback_config());
  Coordination floater(p3, cfg, 2);
  EXPECT_EQ(collect([&] { return floater.take_have_ball(); }, 1).size(), 1u);

  // Another team's robot publishes in its own team's partition: nothing of it reaches team 3.
  forger.publish(pos);
  std::this_thread::sleep_for(200ms);
  EXPECT_TRUE(halfback.take_positions().empty());
  EXPECT_TRUE(halfback.rejected().empty());

  // A forger inside team 3's partition: every bad field is refused and counted.
  dds::Participant p4(test_domain(8), loopback_config());
  dds::Entity pub = dds::make_publisher(p4, dds::Qos().partition(team_partition(3)));
  dds::Entity pos_topic = dds::make_topic(p4, roleswap_dds_Position_desc, kPositionTopic);
  dds::Entity hb_topic = dds::make_topic(p4, roleswap_dds_HaveBall_desc, kHaveBallTopic);
  dds::Entity goalie_topic = dds::make_topic(p4, roleswap_dds_Goalie_desc, kGoalieTopic);
  dds::Entity pos_writer = dds::make_writer(pub, pos_topic, qos::position_writer());
  dds::Entity hb_writer = dds::make_writer(pub, hb_topic, qos::have_ball_writer());
  dds::Entity goalie_writer = dds::make_writer(pub, goalie_topic, qos::goalie_writer());
  const auto matched_by = std::chrono::steady_clock::now() + 10s;
  while ((dds::publication_matched(pos_writer) < 1 || dds::publication_matched(hb_writer) < 1 ||
          dds::publication_matched(goalie_writer) < 1) &&
         std::chrono::steady_clock::now() < matched_by)
    std::this_thread::sleep_for(10ms);
  std::fprintf(stderr, "forger matched %u position readers\n", dds::publication_matched(pos_writer));
  std::this_thread::sleep_for(300ms);
  // Position is keep-last 1 per robot: let the halfback take each forgery before the next.
  auto forge = [&](const PositionSample& s) {
    dds_write(pos_writer.get(), &s);
    std::this_thread::sleep_for(50ms);
    EXPECT_TRUE(halfback.take_positions().empty());
  };
  PositionSample bad = pos;
  bad.team = 3;
  bad.robot = 7;  // not in a team of 4
  forge(bad);
  bad.robot = 2;
  bad.location.x = std::nanf("");
  forge(bad);
  bad.location.x = 5000.0f;
  forge(bad);
  bad.team = 4;
  bad.location.x = 1.0f;
  forge(bad);
  HaveBallSample bad_claim = hb;
  bad_claim.team = 3;
  bad_claim.robot = 2;
  bad_claim.role = 9;
  dds_write(hb_writer.get(), &bad_claim);
  GoalieSample bad_goalie = g;
  bad_goalie.team = 3;
  bad_goalie.robot = 0;
  const int out_of_range_side = 7;
  std::memcpy(&bad_goalie.side, &out_of_range_side, sizeof out_of_range_side);
  dds_write(goalie_writer.get(), &bad_goalie);
  std::this_thread::sleep_for(300ms);
  EXPECT_TRUE(halfback.take_positions().empty());
  EXPECT_TRUE(halfback.take_have_ball().empty());
  EXPECT_TRUE(halfback.take_goalie().empty());
  const ReasonCounts& r = halfback.rejected();
  auto n = [&](const char* k) { return r.count(k) ? r.at(k) : 0; };
  EXPECT_EQ(n("unknown-robot"), 1u);
  EXPECT_EQ(n("not-finite"), 1u);
  EXPECT_EQ(n("out-of-range"), 1u);
  EXPECT_EQ(n("wrong-team"), 1u);
  EXPECT_EQ(n("role-out-of-range"), 1u);
  // In-process delivery hands the sample over without deserialising it, so the enum check is ours
  // (across processes Cyclone's deserialiser may refuse such a value before we see it).
  EXPECT_EQ(n("bad-enum"), 1u);
}

TEST(Drivers, TwoRobotsInOneProcessSwapWithoutDeadlock) {
  Env env;
  std::vector<std::unique_ptr<Driver>> drivers;
  for (RobotId id = 0; id < 2; ++id) {
    DriverOptions o;
    o.team = paper_team(5, 2, Variant::hardened, /*pin_goalie=*/false);
    o.self = id;
    o.seed = 100 + id;
    o.domain_id = test_domain(9);
    o.run_for_us = 20'000'000;  // a bound only: robot 0 stops after its swaps, robot 1 when told
    if (id == 0) {
      o.back_to_back = true;
      o.max_swaps = 50;
    }
    drivers.push_back(std::make_unique<Driver>(o));
  }
  std::thread responder([&] { drivers[1]->run(); });
  drivers[0]->run();
  drivers[1]->request_stop();
  responder.join();
  const DriverStats& s = drivers[0]->stats();
  EXPECT_EQ(s.attempted, 50u);
  EXPECT_EQ(s.committed + s.aborted, 50u);
  EXPECT_GE(s.committed, 45u);  // no loss in-process; an abort could only come from start-up
  EXPECT_TRUE(s.rejected.empty());
  // Two robots, two roles, swapped back and forth: still one each.
  const RoleId r0 = drivers[0]->node().role(), r1 = drivers[1]->node().role();
  EXPECT_NE(r0, r1);
}
