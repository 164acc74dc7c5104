// The fault model: rates (statistical checks with fixed seeds and tolerances of several standard
// deviations), partition shapes, schedules, clocks and determinism.
#include "roleswap/fuzz/fault_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <vector>

namespace roleswap::fuzz {
namespace {

FaultConfig quiet(std::uint8_t robots = 4) {
  FaultConfig c;
  c.robots = robots;
  c.min_delay_us = 1000;
  c.mean_extra_delay_us = 0;
  return c;
}

TEST(FaultConfig, DefaultsValidate) { EXPECT_EQ(FaultConfig{}.validate(), ""); }

TEST(FaultConfig, RejectsOutOfRange) {
  auto bad = [](auto mutate) {
    FaultConfig c;
    mutate(c);
    return c.validate();
  };
  EXPECT_NE(bad([](FaultConfig& c) { c.robots = 1; }), "");
  EXPECT_NE(bad([](FaultConfig& c) { c.robots = 17; }), "");
  EXPECT_NE(bad([](FaultConfig& c) { c.loss = 1.5; }), "");
  EXPECT_NE(bad([](FaultConfig& c) { c.loss = std::nan(""); }), "");
  EXPECT_NE(bad([](FaultConfig& c) { c.dup = -0.1; }), "");
  EXPECT_NE(bad([](FaultConfig& c) { c.pareto_alpha = 1.0; }), "");
  EXPECT_NE(bad([](FaultConfig& c) { c.max_delay_us = c.min_delay_us - 1; }), "");
  EXPECT_NE(bad([](FaultConfig& c) { c.p_bad_to_good = 0; }), "");
  EXPECT_NE(bad([](FaultConfig& c) { c.jitter_us = 5; }), "");  // jitter without reorder
  EXPECT_NE(bad([](FaultConfig& c) { c.partition_per_s = 1, c.partition_shapes = 0; }), "");
  EXPECT_NE(bad([](FaultConfig& c) { c.partition_mean_us = 10; }), "");
  EXPECT_NE(bad([](FaultConfig& c) { c.max_drift_ppm = 1e6; }), "");
  EXPECT_THROW(FaultyNetwork(FaultConfig{.robots = 1}), std::invalid_argument);
}

TEST(FaultConfig, PerfectNetworkDeliversEverythingAfterMinDelay) {
  FaultyNetwork net(quiet());
  for (int i = 0; i < 1000; ++i) {
    const SendVerdict v = net.send(0, 1, i * 10, 44);
    ASSERT_EQ(v.copies, 1);
    EXPECT_EQ(v.arrival[0], i * 10 + 1000);
  }
  EXPECT_EQ(net.stats().total_dropped(), 0u);
}

TEST(FaultRates, IndependentLoss) {
  FaultConfig c = quiet();
  c.loss = 0.3;
  FaultyNetwork net(c);
  const int n = 100'000;
  int lost = 0;
  for (int i = 0; i < n; ++i) lost += net.send(static_cast<RobotId>(i % 4), static_cast<RobotId>((i + 1) % 4), i, 44).delivered() ? 0 : 1;
  // sd = sqrt(n p (1-p)) ~ 145; allow 5 sd.
  EXPECT_NEAR(lost, 30'000, 725);
  EXPECT_EQ(net.stats().dropped[static_cast<std::size_t>(DropReason::loss)], static_cast<std::uint64_t>(lost));
}

TEST(FaultRates, GilbertElliottStationaryLossAndBurstLength) {
  FaultConfig c = quiet();
  c.bursty = true;
  c.p_good_to_bad = 0.02;
  c.p_bad_to_good = 0.2;
  c.loss_good = 0.0;
  c.loss_bad = 1.0;
  FaultyNetwork net(c);
  const int n = 200'000;
  int lost = 0, bursts = 0;
  bool prev_lost = false;
  for (int i = 0; i < n; ++i) {
    const bool l = !net.send(2, 3, i, 44).delivered();
    lost += l;
    if (l && !prev_lost) ++bursts;
    prev_lost = l;
  }
  const double pi_bad = 0.02 / (0.02 + 0.2);  // 0.0909
  EXPECT_NEAR(static_cast<double>(lost) / n, pi_bad, 0.01);
  // With loss_bad = 1 a burst is a bad spell: mean length 1 / p_bad_to_good = 5.
  EXPECT_NEAR(static_cast<double>(lost) / bursts, 5.0, 0.4);
}

TEST(FaultRates, BurstLossIsBurstier) {
  // Same mean loss (~9%), independent versus bursty: bursty has far more long runs of losses.
  auto longest_runs = [](FaultConfig c) {
    FaultyNetwork net(c);
    int run = 0, runs_of_4 = 0;
    for (int i = 0; i < 100'000; ++i) {
      if (!net.send(0, 1, i, 44).delivered()) {
        if (++run == 4) ++runs_of_4;
      } else {
        run = 0;
      }
    }
    return runs_of_4;
  };
  FaultConfig independent = quiet();
  independent.loss = 0.0909;
  FaultConfig bursty = quiet();
  bursty.bursty = true;
  bursty.p_good_to_bad = 0.02;
  bursty.p_bad_to_good = 0.2;
  bursty.loss_bad = 1.0;
  EXPECT_GT(longest_runs(bursty), 10 * longest_runs(independent));
}

TEST(FaultRates, Duplication) {
  FaultConfig c = quiet();
  c.dup = 0.2;
  c.dup_max_lag_us = 1000;
  FaultyNetwork net(c);
  const int n = 100'000;
  long copies = 0;
  for (int i = 0; i < n; ++i) {
    const SendVerdict v = net.send(0, 1, i * 100, 44);
    ASSERT_TRUE(v.delivered());
    for (std::uint8_t k = 1; k < v.copies; ++k) {
      EXPECT_GE(v.arrival[k], v.arrival[k - 1]);
      EXPECT_LE(v.arrival[k], v.arrival[k - 1] + 1000);
    }
    copies += v.copies;
  }
  // E[copies] = 1 + p + p^2 + p^3 = 1.248.
  EXPECT_NEAR(static_cast<double>(copies) / n, 1.248, 0.01);
}

TEST(FaultRates, ExponentialLatencyMean) {
  FaultConfig c = quiet();
  c.min_delay_us = 200;
  c.mean_extra_delay_us = 5000;
  c.reorder = true;  // no FIFO clamping
  c.max_delay_us = 10'000'000;
  FaultyNetwork net(c);
  const int n = 100'000;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const SendVerdict v = net.send(1, 0, 0, 44);
    ASSERT_GE(v.arrival[0], 200);
    sum += static_cast<double>(v.arrival[0]);
  }
  EXPECT_NEAR(sum / n, 5200.0, 100.0);  // sd of the mean ~ 16
}

TEST(FaultRates, ParetoLatencyIsLongTailedAndCapped) {
  FaultConfig c = quiet();
  c.min_delay_us = 0;
  c.mean_extra_delay_us = 3000;
  c.tail = LatencyTail::pareto;
  c.pareto_alpha = 1.5;
  c.reorder = true;
  c.max_delay_us = 100'000;
  FaultyNetwork net(c);
  std::vector<TimeUs> d;
  for (int i = 0; i < 100'000; ++i) d.push_back(net.send(1, 2, 0, 44).arrival[0]);
  std::sort(d.begin(), d.end());
  const double xm = 3000.0 * 0.5 / 1.5;  // 1000
  EXPECT_GE(d.front(), static_cast<TimeUs>(xm) - 1);
  // Median xm 2^(1/alpha) = 1587.
  EXPECT_NEAR(static_cast<double>(d[d.size() / 2]), 1587.0, 40.0);
  // P(X > 100 xm) = 100^-1.5 = 0.001: the tail reaches the cap, which is never exceeded.
  EXPECT_EQ(d.back(), 100'000);
  const auto capped = std::count(d.begin(), d.end(), 100'000);
  EXPECT_NEAR(static_cast<double>(capped), 100.0, 40.0);
}

TEST(FaultOrdering, FifoWithoutReorderButOvertakingWith) {
  for (const bool reorder : {false, true}) {
    FaultConfig c = quiet();
    c.mean_extra_delay_us = 3000;
    c.reorder = reorder;
    if (reorder) c.jitter_us = 2000;
    FaultyNetwork net(c);
    TimeUs last = 0;
    int inversions = 0;
    for (int i = 0; i < 10'000; ++i) {
      const TimeUs at = net.send(0, 3, i * 100, 44).arrival[0];
      if (at < last) ++inversions;
      last = std::max(last, at);
    }
    if (reorder)
      EXPECT_GT(inversions, 1000);
    else
      EXPECT_EQ(inversions, 0);
  }
}

TEST(FaultCapacity, SerialisesAndTailDrops) {
  FaultConfig c = quiet();
  c.bandwidth_bytes_per_s = 1'000'000;  // 1 byte per microsecond
  c.max_queue_us = 50'000;
  FaultyNetwork net(c);
  int delivered = 0;
  TimeUs last = 0;
  for (int i = 0; i < 100; ++i) {
    const SendVerdict v = net.send(0, 1, 0, 1000);  // a burst: 100 ms of traffic at t = 0
    if (!v.delivered()) {
      EXPECT_EQ(v.dropped, DropReason::queue_full);
      continue;
    }
    ++delivered;
    EXPECT_EQ(v.arrival[0], 1000 * delivered + 1000);  // k-th message leaves after k ms
    last = v.arrival[0];
  }
  // Messages are queued while the queue is at most 50 ms long: 51 fit.
  EXPECT_EQ(delivered, 51);
  EXPECT_EQ(last, 52'000);
  // Another link is not affected.
  EXPECT_EQ(net.send(1, 0, 0, 1000).arrival[0], 2000);
}

// ---- partitions ---------------------------------------------------------------------------------

int reachable_count(const PartitionEpisode& p, RobotId x, std::uint8_t n) {
  int k = 0;
  for (RobotId y = 0; y < n; ++y) k += !p.cuts(x, y) ? 1 : 0;
  return k;  // counts itself (never cut)
}

TEST(Partitions, IsolateOne) {
  SplitMix64 rng(7);
  const auto p = FaultyNetwork::make_partition(PartitionShape::isolate_one, 5, rng);
  int isolated = 0;
  for (RobotId x = 0; x < 5; ++x) {
    if (reachable_count(p, x, 5) == 1) {
      ++isolated;
      for (RobotId y = 0; y < 5; ++y) EXPECT_EQ(p.cuts(y, x), y != x);
    } else {
      EXPECT_EQ(reachable_count(p, x, 5), 4);
    }
  }
  EXPECT_EQ(isolated, 1);
}

TEST(Partitions, MajorityMinority) {
  for (const int size : {2, 3, 4, 5, 7, 11, 16}) {
    const auto n = static_cast<std::uint8_t>(size);
    SplitMix64 rng(n);
    const auto p = FaultyNetwork::make_partition(PartitionShape::majority_minority, n, rng);
    const int minority = std::max(1, (n - 1) / 2);
    int in_minority = 0;
    for (RobotId x = 0; x < n; ++x) {
      const int k = reachable_count(p, x, n);
      EXPECT_TRUE(k == minority || k == n - minority) << int(n);
      if (k == minority) ++in_minority;
      for (RobotId y = 0; y < n; ++y) EXPECT_EQ(p.cuts(x, y), p.cuts(y, x));  // symmetric
    }
    if (n - minority != minority) {
      EXPECT_EQ(in_minority, minority);
    }
  }
}

TEST(Partitions, MajoritiesRing) {
  for (const int size : {5, 7, 11, 16}) {
    const auto n = static_cast<std::uint8_t>(size);
    SplitMix64 rng(100 + n);
    const auto p = FaultyNetwork::make_partition(PartitionShape::majorities_ring, n, rng);
    EXPECT_EQ(p.shape, PartitionShape::majorities_ring);
    std::set<std::uint16_t> views;
    for (RobotId x = 0; x < n; ++x) {
      EXPECT_GT(reachable_count(p, x, n), n / 2) << "robot " << int(x) << " of " << int(n);  // sees a majority
      EXPECT_LT(reachable_count(p, x, n), n);                                                // but not everyone
      std::uint16_t view = 0;
      for (RobotId y = 0; y < n; ++y)
        if (!p.cuts(x, y)) view = static_cast<std::uint16_t>(view | (1u << y));
      views.insert(view);
    }
    EXPECT_EQ(views.size(), n);  // no two robots see the same majority
  }
  SplitMix64 rng(1);
  EXPECT_EQ(FaultyNetwork::make_partition(PartitionShape::majorities_ring, 3, rng).shape, PartitionShape::isolate_one);
}

TEST(Partitions, BridgeTalksToBothHalves) {
  SplitMix64 rng(3);
  const auto p = FaultyNetwork::make_partition(PartitionShape::bridge, 7, rng);
  int bridges = 0;
  for (RobotId x = 0; x < 7; ++x)
    if (reachable_count(p, x, 7) == 7) ++bridges;
  EXPECT_EQ(bridges, 1);
  for (RobotId x = 0; x < 7; ++x)
    if (reachable_count(p, x, 7) != 7) {
      EXPECT_EQ(reachable_count(p, x, 7), 4);  // its own half of 3, and the bridge
    }
}

TEST(Partitions, OneWayIsAsymmetric) {
  int deaf = 0, mute = 0;  // shapes where one robot hears nobody / is heard by nobody
  for (std::uint64_t s = 0; s < 20; ++s) {
    SplitMix64 rng(s);
    const auto p = FaultyNetwork::make_partition(PartitionShape::one_way, 4, rng);
    int asymmetric = 0;
    for (RobotId x = 0; x < 4; ++x)
      for (RobotId y = 0; y < 4; ++y)
        if (p.cuts(x, y) && !p.cuts(y, x)) ++asymmetric;
    EXPECT_EQ(asymmetric, 3);
    for (RobotId x = 0; x < 4; ++x) {
      if (reachable_count(p, x, 4) == 1) ++mute;  // x's messages reach nobody
    }
    for (RobotId x = 0; x < 4; ++x) {
      int cut_incoming = 0;
      for (RobotId y = 0; y < 4; ++y) cut_incoming += p.cuts(y, x);
      if (cut_incoming == 3) ++deaf;  // x hears nobody
    }
  }
  EXPECT_GT(mute, 0);  // both directions occur
  EXPECT_GT(deaf, 0);
  EXPECT_EQ(mute + deaf, 20);
}

TEST(Partitions, ScheduleStartsHealsAndStopsAtFaultsUntil) {
  FaultConfig c = quiet(5);
  c.partition_per_s = 2.0;
  c.partition_mean_us = 200'000;
  c.faults_until_us = 20'000'000;
  FaultyNetwork net(c);
  const auto& eps = net.partitions(60'000'000);
  ASSERT_GT(eps.size(), 20u);  // ~ 20 s / (0.5 + 0.2) s
  TimeUs prev_end = 0;
  for (const auto& p : eps) {
    EXPECT_GT(p.start, prev_end - 1);
    EXPECT_GE(p.end - p.start, std::min<TimeUs>(1000, c.faults_until_us - p.start));
    EXPECT_LE(p.end, c.faults_until_us);
    prev_end = p.end;
  }
  // During an episode messages on a cut link are lost; after it heals they flow.
  const PartitionEpisode p = eps[0];
  RobotId a = 0, b = 0;
  for (RobotId x = 0; x < 5; ++x)
    for (RobotId y = 0; y < 5; ++y)
      if (p.cuts(x, y)) a = x, b = y;
  EXPECT_TRUE(net.cut(a, b, p.start));
  EXPECT_FALSE(net.cut(a, b, p.end));
  EXPECT_EQ(net.send(a, b, p.start, 44).dropped, DropReason::partition);
  // A message sent before the partition but arriving inside it is lost too.
  EXPECT_EQ(net.send(a, b, p.start - 500, 44).dropped, DropReason::partition);
  EXPECT_TRUE(net.send(a, b, p.end, 44).delivered());
  for (TimeUs t = c.faults_until_us; t < 60'000'000; t += 100'000) EXPECT_FALSE(net.cut(a, b, t));
  // The event timeline lists every start and heal in order.
  const auto ev = net.events(0, 60'000'000);
  EXPECT_EQ(ev.size(), 2 * eps.size());
  for (std::size_t i = 1; i < ev.size(); ++i) EXPECT_LE(ev[i - 1].at, ev[i].at);
}

TEST(Crashes, ScheduleAndDownWindows) {
  FaultConfig c = quiet(4);
  c.crash_per_s = 0.5;
  c.crash_mean_downtime_us = 300'000;
  c.faults_until_us = 30'000'000;
  FaultyNetwork net(c);
  const auto all = net.crashes(30'000'000);
  // 4 robots x 30 s / (2 s + 0.3 s) ~ 52.
  EXPECT_GT(all.size(), 30u);
  EXPECT_LT(all.size(), 80u);
  for (std::size_t i = 1; i < all.size(); ++i) EXPECT_LE(all[i - 1].down, all[i].down);
  const CrashEpisode e = all[3];
  EXPECT_TRUE(net.down(e.robot, e.down));
  EXPECT_TRUE(net.down(e.robot, e.up - 1));
  EXPECT_FALSE(net.down(e.robot, e.up));
  EXPECT_FALSE(net.down(e.robot, e.down - 1));  // episodes of one robot never overlap or touch
  const RobotId other = static_cast<RobotId>((e.robot + 1) % 4);
  if (!net.down(other, e.down)) {
    EXPECT_EQ(net.send(other, e.robot, e.down, 44).dropped, DropReason::crashed);
  }
  // Restart events follow their crashes.
  int crashes = 0, restarts = 0;
  for (const FaultEvent& ev : net.events(0, 40'000'000)) {
    if (ev.kind == FaultEvent::Kind::crash) ++crashes;
    if (ev.kind == FaultEvent::Kind::restart) ++restarts;
    EXPECT_LE(ev.at, c.faults_until_us);
  }
  EXPECT_EQ(crashes, restarts);
  EXPECT_EQ(static_cast<std::size_t>(crashes), all.size());
}

TEST(FaultsUntil, NoLossAfterFaultsStop) {
  FaultConfig c = quiet();
  c.loss = 0.9;
  c.dup = 0.9;
  c.faults_until_us = 1'000'000;
  FaultyNetwork net(c);
  int lost_before = 0;
  for (int i = 0; i < 1000; ++i) lost_before += !net.send(0, 1, i, 44).delivered();
  EXPECT_GT(lost_before, 800);
  for (int i = 0; i < 1000; ++i) {
    const SendVerdict v = net.send(0, 1, 1'000'000 + i, 44);
    EXPECT_EQ(v.copies, 1);
  }
}

// ---- clocks -------------------------------------------------------------------------------------

TEST(Clocks, OffsetAndDriftWithinRangeMonotoneAndInvertible) {
  FaultConfig c = quiet(16);
  c.max_clock_offset_us = 1'000'000;
  c.max_drift_ppm = 500;
  FaultyNetwork net(c);
  std::set<TimeUs> offsets;
  for (RobotId r = 0; r < 16; ++r) {
    const ClockModel& k = net.clock(r);
    EXPECT_LE(std::abs(k.offset_us), 1'000'000);
    EXPECT_LE(std::abs(k.drift_ppb), 500'000);
    offsets.insert(k.offset_us);
    TimeUs prev = net.local_time(r, 0);
    for (TimeUs t = 1; t < 100'000'000'000; t = t * 3 + 7) {
      const TimeUs l = net.local_time(r, t);
      EXPECT_GE(l, prev);
      prev = l;
      const TimeUs back = net.true_time(r, l);
      EXPECT_LE(back, t);
      EXPECT_GE(net.local_time(r, back), l);
      EXPECT_LT(net.local_time(r, back - 1), l);
    }
  }
  EXPECT_GT(offsets.size(), 10u);
  // Drift: after 1000 s a clock has moved by 1000 s * (1 + drift).
  const ClockModel& k = net.clock(5);
  const TimeUs elapsed = net.local_time(5, 1'000'000'000) - net.local_time(5, 0);
  EXPECT_NEAR(static_cast<double>(elapsed), 1e9 + static_cast<double>(k.drift_ppb), 2.0);
  EXPECT_EQ(net.true_time(5, kNever), kNever);
}

// ---- determinism --------------------------------------------------------------------------------

FaultConfig hostile(std::uint8_t robots) {
  FaultConfig c;
  c.robots = robots;
  c.loss = 0.2;
  c.bursty = true;
  c.p_good_to_bad = 0.05;
  c.dup = 0.2;
  c.reorder = true;
  c.jitter_us = 3000;
  c.tail = LatencyTail::pareto;
  c.mean_extra_delay_us = 2000;
  c.bandwidth_bytes_per_s = 200'000;
  c.max_queue_us = 20'000;
  c.partition_per_s = 1;
  c.crash_per_s = 0.3;
  c.max_clock_offset_us = 5000;
  c.max_drift_ppm = 100;
  return c;
}

std::vector<TimeUs> trace(FaultyNetwork& net, std::uint8_t n, int sends) {
  std::vector<TimeUs> t;
  for (int i = 0; i < sends; ++i) {
    const auto from = static_cast<RobotId>(i % n), to = static_cast<RobotId>((i / n + 1 + i) % n);
    if (from == to) continue;
    const SendVerdict v = net.send(from, to, i * 250, 44);
    t.push_back(static_cast<TimeUs>(v.dropped));
    for (std::uint8_t k = 0; k < v.copies; ++k) t.push_back(v.arrival[k]);
  }
  return t;
}

TEST(Determinism, SameSeedSameFatesDifferentSeedDifferent) {
  FaultConfig c = hostile(6);
  FaultyNetwork a(c, 42), b(c, 42), other(c, 43);
  const auto ta = trace(a, 6, 20'000);
  EXPECT_EQ(ta, trace(b, 6, 20'000));
  EXPECT_NE(ta, trace(other, 6, 20'000));
  EXPECT_EQ(a.events(0, 10'000'000).size(), b.events(0, 10'000'000).size());
}

TEST(Determinism, ALinksFateDoesNotDependOnOtherLinks) {
  FaultConfig c = hostile(4);
  FaultyNetwork alone(c, 9), busy(c, 9);
  std::vector<TimeUs> a, b;
  for (int i = 0; i < 5000; ++i) {
    const SendVerdict v = alone.send(0, 1, i * 1000, 44);
    a.push_back(v.delivered() ? v.arrival[0] : -1);
    // The other network also carries traffic on other links, and asks for the schedule out of order.
    busy.send(2, 3, i * 1000, 44);
    busy.send(1, 0, i * 1000, 44);
    if (i % 100 == 0) busy.events(0, 50'000'000);
    const SendVerdict w = busy.send(0, 1, i * 1000, 44);
    b.push_back(w.delivered() ? w.arrival[0] : -1);
  }
  EXPECT_EQ(a, b);
}

TEST(Determinism, LazyScheduleDoesNotDependOnQueryOrder) {
  FaultConfig c = hostile(8);
  FaultyNetwork step(c, 5), jump(c, 5);
  for (TimeUs t = 0; t <= 30'000'000; t += 10'000) step.down(3, t);
  jump.down(3, 30'000'000);
  const auto a = step.crashes(30'000'000), b = jump.crashes(30'000'000);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(a[i].down == b[i].down && a[i].up == b[i].up);
  EXPECT_EQ(step.partitions(30'000'000).size(), jump.partitions(30'000'000).size());
}

TEST(MsRange, ParsesRangesAndSinglesInMicrosecondsWithTheCallersBound) {
  using R = std::optional<std::pair<TimeUs, TimeUs>>;
  EXPECT_EQ(parse_ms_range("1..20", 60'000), R(std::pair<TimeUs, TimeUs>{1'000, 20'000}));
  EXPECT_EQ(parse_ms_range("0.5..2.25", 60'000), R(std::pair<TimeUs, TimeUs>{500, 2'250}));
  EXPECT_EQ(parse_ms_range("0..0", 10), R(std::pair<TimeUs, TimeUs>{0, 0}));
  EXPECT_EQ(parse_ms_range("10000..10000", 10'000), R(std::pair<TimeUs, TimeUs>{10'000'000, 10'000'000}));
  EXPECT_EQ(parse_ms_range("5", 60'000, true), R(std::pair<TimeUs, TimeUs>{5'000, 5'000}));
  EXPECT_FALSE(parse_ms_range("5", 60'000));  // a single value only when the caller allows it
  EXPECT_FALSE(parse_ms_range("10000..10001", 10'000));
  for (const char* bad : {"", "..", "a..b", "20..1", "-1..3", "1..2x", "1...2", "1..", "..2", "5.", ".5..1", "1.2.3..4",
                          "0.0001..1", "1..99999999999", " 1..2", "1..2 "})
    EXPECT_FALSE(parse_ms_range(bad, 60'000, true)) << "'" << bad << "'";
}

TEST(HoldBack, HeldMessagesAreOvertakenAndCountedWithoutShiftingOtherDraws) {
  FaultConfig c;
  c.robots = 2;
  c.min_delay_us = 1'000;
  c.mean_extra_delay_us = 0;
  c.reorder = true;
  c.jitter_us = 500;
  FaultConfig held = c;
  held.hold_back = 0.5;
  held.hold_back_us = 10'000;
  FaultyNetwork plain(c, 9), with(held, 9);
  int n_held = 0;
  for (int i = 0; i < 2000; ++i) {
    const SendVerdict a = plain.send(0, 1, i * 100, 44), b = with.send(0, 1, i * 100, 44);
    ASSERT_TRUE(a.delivered() && b.delivered());
    // Same draws: the arrival differs exactly by the hold when held.
    EXPECT_EQ(b.arrival[0], a.arrival[0] + (b.held_back ? 10'000 : 0));
    n_held += b.held_back;
  }
  EXPECT_NEAR(n_held / 2000.0, 0.5, 0.05);
  EXPECT_EQ(with.stats().held_back, static_cast<std::uint64_t>(n_held));
  FaultConfig bad = held;
  bad.reorder = false;
  bad.jitter_us = 0;
  EXPECT_NE(bad.validate(), "");  // hold-back needs reordering
}

TEST(Swarm, OneSeedDrawsAValidConfigurationReproducibly) {
  std::set<int> sizes;
  int with_loss = 0, with_partitions = 0, with_crashes = 0;
  for (std::uint64_t s = 0; s < 500; ++s) {
    const FaultConfig c = FaultConfig::swarm(s);
    ASSERT_EQ(c.validate(), "") << "seed " << s << "\n" << c.describe();
    EXPECT_EQ(c.to_json(), FaultConfig::swarm(s).to_json());
    EXPECT_EQ(c.seed, s);
    sizes.insert(c.robots);
    with_loss += c.loss > 0;
    with_partitions += c.partition_per_s > 0;
    with_crashes += c.crash_per_s > 0;
    FaultyNetwork net(c);  // constructible
  }
  EXPECT_EQ(sizes.size(), 15u);  // every size 2..16 drawn
  EXPECT_NEAR(with_loss, 250, 60);
  EXPECT_NEAR(with_partitions, 250, 60);
  EXPECT_NEAR(with_crashes, 250, 60);
  EXPECT_NE(FaultConfig::swarm(1).to_json(), FaultConfig::swarm(2).to_json());
  EXPECT_EQ(FaultConfig::swarm(7, 11).robots, 11);
  const std::string d = FaultConfig::swarm(77).describe();
  EXPECT_NE(d.find("seed 77"), std::string::npos);
  EXPECT_NE(d.find("partitions"), std::string::npos);
  EXPECT_NE(FaultConfig::swarm(77).to_json().find("\"seed\":77"), std::string::npos);
}

}  // namespace
}  // namespace roleswap::fuzz
