// Transport logic without DDS traffic: sample validation, the chaos decorator, the conflict
// checker, proposals, the durable-state file, argument parsing, the loopback configuration.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "roleswap/transport/chaos.hpp"
#include "roleswap/transport/cli.hpp"
#include "roleswap/transport/codec.hpp"
#include "roleswap/transport/monitor.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/team.hpp"

using namespace roleswap;
using namespace roleswap::transport;

namespace {

TeamConfig team() { return paper_team(7, 4, Variant::hardened); }

Message lock_from(RobotId from, RobotId to) {
  Message m;
  m.type = MsgType::lock;
  m.team = 7;
  m.from = from;
  m.to = to;
  m.attempt = Attempt{5, 0, from};
  return m;
}

DecodeError verdict(const ProtocolSample& s, RobotId self = 2) { return from_sample(s, team(), self).error; }

}  // namespace

TEST(Codec, ValidSampleRoundTripsForEveryReceiver) {
  Message m = lock_from(1, 0);
  const ProtocolSample s = to_sample(m, robot_bit(0) | robot_bit(2) | robot_bit(3), 4);
  for (RobotId self : {RobotId{0}, RobotId{2}, RobotId{3}}) {
    const Decoded d = from_sample(s, team(), self);
    ASSERT_TRUE(d.ok()) << to_string(d.error);
    Message expected = m;
    expected.to = self;
    EXPECT_EQ(d.message, expected);
  }
  // A receiver outside the set is told it is not addressed (the reader filter drops these anyway).
  EXPECT_EQ(from_sample(s, team(), 1).error, DecodeError::inconsistent);
}

TEST(Codec, SwapCarriesThePlan) {
  Message m = lock_from(1, 2);
  m.type = MsgType::swap;
  m.plan = TeamConfig::identity_assignment(4);
  std::swap(m.plan[1], m.plan[2]);
  const Decoded d = from_sample(to_sample(m, robot_bit(2), 4), team(), 2);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d.message.plan, m.plan);
}

TEST(Codec, EveryMalformedFieldIsRefusedWithItsReason) {
  const ProtocolSample good = to_sample(lock_from(1, 2), robot_bit(2), 4);
  ASSERT_EQ(verdict(good), DecodeError::ok);
  auto with = [&](auto change) {
    ProtocolSample s = good;
    change(s);
    return verdict(s);
  };
  EXPECT_EQ(with([](ProtocolSample& s) { s.team = 8; }), DecodeError::wrong_team);
  EXPECT_EQ(with([](ProtocolSample& s) { s.robots = 5; }), DecodeError::wrong_team_size);
  EXPECT_EQ(with([](ProtocolSample& s) { s.from = 9; }), DecodeError::unknown_robot);
  EXPECT_EQ(with([](ProtocolSample& s) { s.to_mask |= robot_bit(12); }), DecodeError::unknown_robot);
  EXPECT_EQ(with([](ProtocolSample& s) { s.to_mask |= robot_bit(1); }), DecodeError::sender_is_receiver);
  EXPECT_EQ(with([](ProtocolSample& s) { s.attempt_initiator = 14; }), DecodeError::unknown_robot);
  EXPECT_EQ(with([](ProtocolSample& s) { s.attempt_initiator = 3; }), DecodeError::inconsistent);
  EXPECT_EQ(with([](ProtocolSample& s) { s.type = 0; }), DecodeError::bad_type);
  EXPECT_EQ(with([](ProtocolSample& s) { s.type = 42; }), DecodeError::bad_type);
  EXPECT_EQ(with([](ProtocolSample& s) { s.version = 2; }), DecodeError::bad_version);
  EXPECT_EQ(with([](ProtocolSample& s) { s.role = 4; }), DecodeError::role_out_of_range);
  EXPECT_EQ(with([](ProtocolSample& s) { s.plan[0] = 1; }), DecodeError::inconsistent);  // a LOCK has no plan
  std::uint8_t tag[4] = {1, 2, 3, 4};
  EXPECT_EQ(with([&](ProtocolSample& s) {
              s.auth._length = 4;
              s.auth._buffer = tag;
            }),
            DecodeError::inconsistent);
  // A SWAP whose plan moves the pinned goalie, or names a role twice.
  ProtocolSample swap = good;
  swap.type = static_cast<std::uint8_t>(MsgType::swap);
  for (std::size_t r = 0; r < 16; ++r) swap.plan[r] = r < 4 ? static_cast<std::uint8_t>(r) : 0xFF;
  EXPECT_EQ(verdict(swap), DecodeError::ok);
  swap.plan[0] = 1;
  swap.plan[1] = 0;
  EXPECT_EQ(verdict(swap), DecodeError::bad_assignment);
  swap.plan[0] = 0;
  swap.plan[1] = 2;
  EXPECT_EQ(verdict(swap), DecodeError::bad_assignment);
}

TEST(Codec, SameButReceiverGroupsBroadcastCopiesOnly) {
  const Message a = lock_from(1, 0), b = lock_from(1, 2);
  EXPECT_TRUE(same_but_receiver(a, b));
  Message c = b;
  c.detail = 1;
  EXPECT_FALSE(same_but_receiver(a, c));
}

TEST(Codec, AnnouncementsAreValidated) {
  Announcement a;
  a.team = 7;
  a.robot = 3;
  a.role = 2;
  a.robots = 4;
  a.attempt = Attempt{3, 0, 1};
  Announcement out;
  EXPECT_EQ(from_sample(to_sample(a), team(), out), AnnouncementError::ok);
  EXPECT_EQ(out.role, 2);
  auto with = [&](auto change) {
    RoleAnnouncementSample s = to_sample(a);
    change(s);
    return from_sample(s, team(), out);
  };
  EXPECT_EQ(with([](RoleAnnouncementSample& s) { s.team = 1; }), AnnouncementError::wrong_team);
  EXPECT_EQ(with([](RoleAnnouncementSample& s) { s.robots = 3; }), AnnouncementError::wrong_team_size);
  EXPECT_EQ(with([](RoleAnnouncementSample& s) { s.robot = 4; }), AnnouncementError::unknown_robot);
  EXPECT_EQ(with([](RoleAnnouncementSample& s) { s.role = 4; }), AnnouncementError::role_out_of_range);
  EXPECT_EQ(with([](RoleAnnouncementSample& s) { s.attempt_initiator = 9; }), AnnouncementError::bad_attempt);
  EXPECT_EQ(with([](RoleAnnouncementSample& s) { s.role = 0xFF; }), AnnouncementError::ok);
}

TEST(Chaos, InactiveChaosSendsEverythingAtOnceInOrder) {
  Chaos chaos({}, 1);
  for (RobotId to = 0; to < 3; ++to) chaos.submit(lock_from(3, to), 100);
  std::vector<Message> due;
  chaos.take_due(100, due);
  ASSERT_EQ(due.size(), 3u);
  for (RobotId to = 0; to < 3; ++to) EXPECT_EQ(due[to].to, to);
  EXPECT_EQ(chaos.next_due(), kNever);
}

TEST(Chaos, SameSeedSameFaults) {
  ChaosOptions o;
  o.loss = 0.3;
  o.duplicate = 0.2;
  o.reorder = 0.1;
  o.delay_min_us = 100;
  o.delay_max_us = 5000;
  auto run = [&](std::uint64_t seed) {
    Chaos chaos(o, seed);
    std::vector<std::pair<TimeUs, RobotId>> sent;
    for (int i = 0; i < 500; ++i) chaos.submit(lock_from(1, static_cast<RobotId>(i % 4 == 1 ? 0 : i % 4)), i * 10);
    std::vector<Message> due;
    for (TimeUs t = 0; t < 20'000; t += 7) {
      due.clear();
      chaos.take_due(t, due);
      for (const auto& m : due) sent.emplace_back(t, m.to);
    }
    return sent;
  };
  EXPECT_EQ(run(42), run(42));
  EXPECT_NE(run(42), run(43));
}

TEST(Chaos, RatesMatchTheOptions) {
  ChaosOptions o;
  o.loss = 0.3;
  o.duplicate = 0.2;
  o.delay_min_us = 1000;
  o.delay_max_us = 3000;
  Chaos chaos(o, 7);
  const int n = 20'000;
  for (int i = 0; i < n; ++i) chaos.submit(lock_from(1, 2), 0);
  const auto& s = chaos.stats();
  EXPECT_NEAR(static_cast<double>(s.dropped) / n, 0.3, 0.02);
  EXPECT_NEAR(static_cast<double>(s.duplicated) / static_cast<double>(n - s.dropped), 0.2, 0.02);
  EXPECT_EQ(chaos.pending(), (n - s.dropped) + s.duplicated);
  EXPECT_GE(chaos.next_due(), 1000);
  std::vector<Message> due;
  chaos.take_due(999, due);
  EXPECT_TRUE(due.empty());
  chaos.take_due(3000, due);
  EXPECT_EQ(due.size(), chaos.stats().submitted - s.dropped + s.duplicated);
}

TEST(Chaos, ReorderLetsLaterMessagesOvertake) {
  ChaosOptions o;
  o.reorder = 1.0;  // every message held back ...
  Chaos chaos(o, 3);
  chaos.submit(lock_from(1, 2), 0);
  std::vector<Message> due;
  chaos.take_due(0, due);
  EXPECT_TRUE(due.empty());
  EXPECT_GT(chaos.next_due(), 0);
  EXPECT_EQ(chaos.stats().reordered, 1u);
}

TEST(Chaos, DecisionsAreTheSharedFaultModels) {
  // The decorator runs on roleswap::faults: every active submit is one FaultyNetwork::send, and its
  // drops are the fault model's.
  ChaosOptions o;
  o.loss = 0.25;
  o.duplicate = 0.1;
  o.reorder = 0.05;
  o.delay_min_us = 200;
  o.delay_max_us = 900;
  Chaos chaos(o, 5);
  for (int i = 0; i < 1000; ++i) chaos.submit(lock_from(1, static_cast<RobotId>(2 + i % 2)), i * 10);
  const auto& net = chaos.fault_model().stats();
  EXPECT_EQ(net.sends, chaos.stats().submitted);
  EXPECT_EQ(net.total_dropped(), chaos.stats().dropped);
  EXPECT_EQ(net.held_back, chaos.stats().reordered);
  EXPECT_GT(chaos.stats().reordered, 0u);
  EXPECT_DOUBLE_EQ(chaos.fault_model().config().loss, 0.25);
  ChaosOptions bad;
  bad.loss = 2;
  EXPECT_THROW(Chaos(bad, 1), std::invalid_argument);
}

TEST(Chaos, BadOptionsAreRefused) {
  ChaosOptions o;
  o.loss = 1.5;
  EXPECT_NE(o.check(), nullptr);
  o.loss = 0.1;
  o.delay_min_us = 10;
  o.delay_max_us = 5;
  EXPECT_NE(o.check(), nullptr);
  o.delay_max_us = 10;
  EXPECT_EQ(o.check(), nullptr);
}

namespace {
Announcement ann(RobotId robot, std::uint32_t counter, RoleId role, std::uint16_t incarnation = 0) {
  Announcement a;
  a.team = 7;
  a.robot = robot;
  a.counter = counter;
  a.role = role;
  a.robots = 4;
  a.incarnation = incarnation;
  return a;
}
}  // namespace

TEST(ConflictChecker, ReleaseBeforeTakeIsNoConflict) {
  ConflictChecker c(team());
  for (RobotId r = 0; r < 4; ++r) c.observe(ann(r, 0, r), 0);
  c.observe(ann(1, 1, kNoRole), 100);  // 1 lets go of role 1
  c.observe(ann(2, 1, kNoRole), 110);  // 2 lets go of role 2
  c.observe(ann(2, 2, 1), 200);        // 2 takes role 1
  c.observe(ann(1, 2, 2), 210);        // 1 takes role 2
  EXPECT_TRUE(c.conflicts(1000).empty());
  EXPECT_EQ(c.current_roles(), (std::vector<RoleId>{0, 2, 1, 3}));
}

TEST(ConflictChecker, OverlapIsReportedWithItsInterval) {
  ConflictChecker c(team());
  for (RobotId r = 0; r < 4; ++r) c.observe(ann(r, 0, r), 0);
  c.observe(ann(2, 1, 1), 100);        // 2 takes role 1 while 1 still holds it
  c.observe(ann(1, 1, kNoRole), 150);  // 1 lets go
  const auto cs = c.conflicts(1000);
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_EQ(cs[0].role, 1);
  EXPECT_EQ(cs[0].first, 1);
  EXPECT_EQ(cs[0].second, 2);
  EXPECT_EQ(cs[0].start_ns, 100);
  EXPECT_EQ(cs[0].end_ns, 150);
}

TEST(ConflictChecker, OrderIsByCounterNotArrival) {
  ConflictChecker c(team());
  c.observe(ann(1, 0, 1), 0);
  c.observe(ann(2, 0, 2), 0);
  // Arrive out of order: 1's release (counter 1) after its later take (counter 2).
  c.observe(ann(1, 2, 3), 300);
  c.observe(ann(1, 1, kNoRole), 100);
  c.observe(ann(2, 1, 1), 200);
  EXPECT_TRUE(c.conflicts(1000).empty());
  EXPECT_FALSE(c.observe(ann(1, 1, kNoRole), 100));  // duplicate
  EXPECT_EQ(c.duplicates(), 1u);
}

TEST(ConflictChecker, DepartureAndRestartEndTheOldLife) {
  ConflictChecker c(team());
  c.observe(ann(1, 0, 1), 0);
  c.departed(1, 50);
  c.observe(ann(2, 0, 1), 100);  // someone else takes role 1 after robot 1 is gone
  EXPECT_TRUE(c.conflicts(1000).empty());
  ConflictChecker d(team());
  d.observe(ann(1, 0, 1), 0);
  d.observe(ann(1, 0, kNoRole, 1), 80);  // restarted, holding nothing
  d.observe(ann(2, 0, 1), 100);
  EXPECT_TRUE(d.conflicts(1000).empty());
  d.observe(ann(3, 0, 1), 120);  // but two live holders conflict, still open at the end
  const auto cs = d.conflicts(1000);
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_EQ(cs[0].end_ns, -1);
}

TEST(Proposal, RandomProposalsAreValidKeepThePinAndChangeSomething) {
  const TeamConfig cfg = team();
  SplitMix64 rng(11);
  Assignment current = cfg.initial;
  std::set<std::vector<int>> seen;
  for (int i = 0; i < 200; ++i) {
    const Assignment p = random_proposal(cfg, current, rng);
    ASSERT_EQ(check_assignment(cfg, p), AssignmentError::ok);
    EXPECT_EQ(p[0], 0);
    EXPECT_NE(p, current);
    seen.insert({p[1], p[2], p[3]});
    current = p;
  }
  EXPECT_EQ(seen.size(), 6u);  // every permutation of roles 1..3 over robots 1..3
  SplitMix64 a(5), b(5);
  EXPECT_EQ(random_proposal(cfg, cfg.initial, a), random_proposal(cfg, cfg.initial, b));
}

TEST(Proposal, UnpinnedGoalieMoves) {
  const TeamConfig cfg = paper_team(1, 4, Variant::hardened, false);
  SplitMix64 rng(1);
  bool moved = false;
  for (int i = 0; i < 50; ++i) moved = moved || random_proposal(cfg, cfg.initial, rng)[0] != 0;
  EXPECT_TRUE(moved);
}

TEST(DurableFile, RoundTripsKeepsTheNewestAndRefusesDamage) {
  const auto dir = std::filesystem::temp_directory_path() / ("roleswap-durable-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Durable d;
  d.incarnation = 3;
  d.promised = Attempt{10, 1, 3};
  d.last_decided = Attempt{9, 3, 2};
  d.last_committed = true;
  {
    DurableFile f(dir, 7, 2, false);
    EXPECT_FALSE(f.load().has_value());
    f.store(d);
    d.promised.seq = 11;
    f.store(d);  // the other slot
    d.promised.seq = 12;
    f.store(d);  // back to the first
  }
  DurableFile f(dir, 7, 2, false);
  ASSERT_TRUE(f.load().has_value());
  EXPECT_EQ(*f.load(), d);
  // A write torn in the middle damages only its slot: the previous record survives.
  {
    std::fstream io(f.path(), std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(static_cast<std::streamoff>(32 * (3 % 2) + 20));  // generation 3 went to slot 1
    io.put('\x5a');
  }
  ASSERT_TRUE(f.load().has_value());
  EXPECT_EQ(f.load()->promised.seq, 11u);
  // Another robot's file under this robot's name, a truncated file, garbage: all refused, clearly.
  {
    DurableFile other(dir, 7, 1, false);
    other.store(d);
    std::filesystem::copy_file(other.path(), f.path(), std::filesystem::copy_options::overwrite_existing);
  }
  EXPECT_THROW(DurableFile(dir, 7, 2, false).load(), std::runtime_error);
  std::filesystem::resize_file(f.path(), 10);
  EXPECT_THROW(DurableFile(dir, 7, 2, false).load(), std::runtime_error);
  {
    std::ofstream garbage(f.path(), std::ios::trunc | std::ios::binary);
    garbage << std::string(64, 'x');
  }
  EXPECT_THROW(DurableFile(dir, 7, 2, false).load(), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(Cli, DelayRangesAndVariantsParse) {
  EXPECT_EQ(parse_delay_range("5"), std::make_pair(TimeUs{5000}, TimeUs{5000}));
  EXPECT_EQ(parse_delay_range("1..20"), std::make_pair(TimeUs{1000}, TimeUs{20000}));
  EXPECT_FALSE(parse_delay_range("20..1"));
  EXPECT_FALSE(parse_delay_range("a..b"));
  EXPECT_FALSE(parse_delay_range("-1"));
  EXPECT_FALSE(parse_delay_range(""));
  EXPECT_FALSE(parse_delay_range("1..99999999"));
  EXPECT_EQ(parse_variant("paper-resend"), Variant::paper_resend);
  EXPECT_FALSE(parse_variant("paper"));
}

TEST(Config, LoopbackFileAndBuiltInConfigurationAgree) {
  const std::string file = resolve_config(ROLESWAP_LOOPBACK_XML);
  const std::string built = loopback_config();
  auto squash = [](std::string s) {
    // Compare the elements only: drop comments, whitespace and the schema namespace.
    std::string out;
    for (std::size_t i = 0; i < s.size();) {
      if (s.compare(i, 4, "<!--") == 0) {
        i = s.find("-->", i) + 3;
        continue;
      }
      if (!std::isspace(static_cast<unsigned char>(s[i]))) out += s[i];
      ++i;
    }
    const std::string ns = "xmlns=\"https://cdds.io/config\"";
    if (auto p = out.find(ns); p != std::string::npos) out.erase(p, ns.size());
    return out;
  };
  EXPECT_EQ(squash(file), squash(built));
  for (const char* must : {"127.0.0.1", "<AllowMulticast>false</AllowMulticast>", "<Peer address=\"127.0.0.1\"/>"})
    EXPECT_NE(built.find(must), std::string::npos) << must;
  EXPECT_EQ(resolve_config(""), built);
  EXPECT_EQ(compose_config("", {"<CycloneDDS/>"}), built + ",<CycloneDDS/>");
  EXPECT_EQ(compose_config("", {}), built);
  EXPECT_THROW(resolve_config("/nonexistent/cyclone.xml"), std::runtime_error);
  EXPECT_NE(team_partition(1), team_partition(2));
  EXPECT_EQ(sender_partition(1, 2).rfind(team_partition(1) + ".", 0), 0u);
  EXPECT_EQ(direct_partition(1, 2, 3).rfind(sender_partition(1, 2) + ".", 0), 0u);
  EXPECT_NE(sender_partition(1, 1), sender_partition(1, 2));
  EXPECT_NE(direct_partition(1, 1, 2), direct_partition(1, 2, 1));
  // The grant pattern of a robot's direct partitions covers them and nobody else's.
  EXPECT_EQ(direct_partition_pattern(1, 2), sender_partition(1, 2) + ".to.*");
}
