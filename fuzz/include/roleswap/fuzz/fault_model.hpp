// The fault model: one implementation of everything a hostile network, a crashing robot and a
// drifting clock can do, shared by the chaos fuzzer (roleswap-fuzz), the simulator's chaos network
// and the DDS chaos decorator.
//
// It is generic over the payload: given (from, to, send time, size) it decides whether a message is
// lost and, if not, when each copy of it arrives. It never holds messages, so a host that carries
// protocol messages in simulated time and one that carries bytes in wall time use it alike.
//
// Determinism: every choice comes from roleswap::SplitMix64 streams derived from one 64-bit seed.
// Each directed link has its own stream, and the partition/crash/clock schedules have theirs, so a
// link's decisions depend only on the seed and on the sends made on that link: two processes that
// build FaultyNetwork(config, seed) agree on every partition and crash, and a host may interleave
// sends on different links in any order (threads, processes) without changing any link's fate.
//
// Units: time in microseconds (TimeUs), rates as probabilities in [0, 1] per message, or as expected
// events per second of (true, host) time. Ranges are documented per field and checked by validate().
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "roleswap/rng.hpp"
#include "roleswap/types.hpp"

namespace roleswap::fuzz {

/// The distribution of the variable part of a message's latency.
enum class LatencyTail : std::uint8_t {
  exponential = 0,  ///< memoryless: extra ~ Exp(mean)
  pareto = 1,       ///< long-tailed: extra ~ Pareto(alpha) scaled to the same mean
};
const char* to_string(LatencyTail t);

/// Jepsen's partition shapes (jepsen.nemesis: partition-random-node, partition-random-halves,
/// partition-majorities-ring, bridge) plus an asymmetric one-way cut.
enum class PartitionShape : std::uint8_t {
  isolate_one = 0,        ///< one robot cut off from all others, both ways
  majority_minority = 1,  ///< a random majority and the minority cannot talk
  majorities_ring = 2,    ///< every robot sees a majority, no two robots see the same majority
  bridge = 3,             ///< two halves that only one robot (the bridge) talks to
  one_way = 4,            ///< one robot hears nobody (or nobody hears it) but the other direction works
};
inline constexpr std::uint8_t kPartitionShapeCount = 5;
inline constexpr std::uint8_t kAllPartitionShapes = (1u << kPartitionShapeCount) - 1u;
const char* to_string(PartitionShape s);

/// Why a message was not delivered.
enum class DropReason : std::uint8_t {
  none = 0,
  loss,         ///< independent loss
  burst,        ///< Gilbert-Elliott bursty loss
  partition,    ///< the link is cut at the send or the arrival time
  crashed,      ///< the sender is down when sending, or the receiver is down when it arrives
  queue_full,   ///< the link's queue was longer than max_queue_us (tail drop)
};
inline constexpr std::uint8_t kDropReasonCount = 6;
const char* to_string(DropReason r);

/// Every rate of the fault model. Zero everywhere (the default) is a perfect network with
/// `min_delay_us` latency. Ranges: see each field; validate() checks them all.
struct FaultConfig {
  std::uint64_t seed = 1;    ///< the seed the FaultConfig was drawn from (swarm) or given; informative
  std::uint8_t robots = 4;   ///< team size, 2..16

  // ---- latency: min_delay + extra, capped at max_delay ------------------------------------------
  TimeUs min_delay_us = 500;          ///< [0, 10 s]
  TimeUs mean_extra_delay_us = 500;   ///< [0, 10 s] mean of the variable part
  LatencyTail tail = LatencyTail::exponential;
  double pareto_alpha = 1.5;          ///< (1, 10]: smaller is heavier-tailed (only for pareto)
  TimeUs max_delay_us = 1'000'000;    ///< [min_delay, 60 s]: no copy takes longer (tails are cut here)

  // ---- reordering ---------------------------------------------------------------------------------
  /// false: each directed link is FIFO (a copy never overtakes an earlier one on its link).
  /// true: copies may overtake; `jitter_us` adds uniform [0, jitter] on top of the latency.
  bool reorder = false;
  TimeUs jitter_us = 0;               ///< [0, 60 s]
  /// With reorder: the chance that a message is held back `hold_back_us` more, so that later ones
  /// overtake it (the DDS decorator's --reorder P). Drawn from the jitter draw: no extra draw.
  double hold_back = 0.0;             ///< [0, 1]
  TimeUs hold_back_us = 0;            ///< [0, 60 s]

  // ---- loss ---------------------------------------------------------------------------------------
  double loss = 0.0;                  ///< [0, 1] independent loss per message
  /// Gilbert-Elliott two-state bursty loss, per directed link. Before each message the link moves
  /// good->bad with p_good_to_bad and bad->good with p_bad_to_good; then it loses the message with
  /// loss_good or loss_bad. Stationary loss = pi_bad*loss_bad + (1-pi_bad)*loss_good with
  /// pi_bad = p_gb/(p_gb+p_bg); mean burst length (in messages) = 1/p_bg.
  bool bursty = false;
  double p_good_to_bad = 0.0;         ///< [0, 1]
  double p_bad_to_good = 0.25;        ///< (0, 1]
  double loss_good = 0.0;             ///< [0, 1]
  double loss_bad = 0.75;             ///< [0, 1]

  // ---- duplication: a replay of an old packet, later ------------------------------------------------
  double dup = 0.0;                   ///< [0, 1] chance of one more copy (drawn again per copy, at most kMaxCopies)
  TimeUs dup_max_lag_us = 200'000;    ///< [0, 60 s] a copy arrives uniform [0, lag] after the one before

  // ---- link capacity: serialisation and a bounded queue per directed link ------------------------
  std::uint64_t bandwidth_bytes_per_s = 0;  ///< 0 = unlimited, else [1, 10^10]
  TimeUs max_queue_us = 0;                  ///< 0 = unbounded queue, else [1, 60 s]: tail drop beyond

  // ---- partitions: episodes of one shape, one at a time, Poisson starts -----------------------------
  double partition_per_s = 0.0;             ///< [0, 100] expected starts per second while healed
  TimeUs partition_mean_us = 500'000;       ///< [1 ms, 600 s] mean duration (exponential, >= 1 ms)
  std::uint8_t partition_shapes = kAllPartitionShapes;  ///< bit per PartitionShape; non-zero if partitions on

  // ---- crashes: per robot Poisson crashes, restart after an exponential downtime --------------------
  double crash_per_s = 0.0;                 ///< [0, 100] expected crashes per robot per second while up
  TimeUs crash_mean_downtime_us = 200'000;  ///< [1 ms, 600 s]

  // ---- clocks: local = true + offset + true*drift -------------------------------------------------
  TimeUs max_clock_offset_us = 0;           ///< [0, 3600 s]: offset uniform in [-max, max]
  double max_drift_ppm = 0.0;               ///< [0, 100000]: drift uniform in [-max, max] ppm

  // ---- when faults stop (liveness mode) ---------------------------------------------------------------
  /// From this true time on: no loss, duplication, queue drop, partition or crash (running episodes
  /// end here, crashed robots restart here). Latency, reordering and clock drift continue.
  TimeUs faults_until_us = kNever;          ///< [0, kNever]

  /// An empty string when every field is in range, else what is wrong (the first problem found).
  std::string validate() const;
  /// One line per setting, human-readable.
  std::string describe() const;
  /// The configuration as one JSON object (keys = field names; enums as strings).
  std::string to_json() const;

  bool any_fault() const;

  /// Swarm testing (Groce et al., ISSTA 2012): one seed draws the team size (2..16), which fault
  /// kinds are on (each with probability 1/2) and every rate. Same seed, same configuration, on
  /// every platform. The result always validate()s.
  static FaultConfig swarm(std::uint64_t seed);
  /// As swarm(), but with the team size fixed.
  static FaultConfig swarm(std::uint64_t seed, std::uint8_t robots);
};

inline constexpr std::size_t kMaxCopies = 4;  ///< original plus at most three duplicates

/// The fate of one send: dropped (with the reason), or delivered once or more at these times.
struct SendVerdict {
  DropReason dropped = DropReason::none;
  std::uint8_t copies = 0;                      ///< 0 when dropped
  std::array<TimeUs, kMaxCopies> arrival{};     ///< true arrival time of each copy (arrival[0] = original)
  bool held_back = false;                       ///< the original was held back (hold_back)
  bool delivered() const { return copies > 0; }
};

/// One partition episode: during [start, end) the links in `cut` carry nothing.
struct PartitionEpisode {
  TimeUs start = 0;
  TimeUs end = 0;
  PartitionShape shape = PartitionShape::isolate_one;
  /// cut[from] has bit `to` set when from -> to is cut.
  std::array<std::uint16_t, kMaxRobots> cut{};
  bool cuts(RobotId from, RobotId to) const { return (cut[from] >> to) & 1u; }
};

/// One crash of one robot: down during [down, up). At `down` it loses its volatile state; at `up` the
/// host restarts it (Node::restarted) from its durable record.
struct CrashEpisode {
  RobotId robot = kNoRobot;
  TimeUs down = 0;
  TimeUs up = 0;
};

/// A robot's clock: local = true + offset + true * drift_ppb / 10^9.
struct ClockModel {
  TimeUs offset_us = 0;
  std::int64_t drift_ppb = 0;  ///< parts per billion, |drift| < 10^8
  TimeUs local(TimeUs true_time) const;
  /// The earliest true time at which local(t) >= local_time: when to fire a timer armed at local_time.
  TimeUs true_at(TimeUs local_time) const;
};

/// A schedule change that the host must act upon (crash/restart a robot) or may log (partitions).
struct FaultEvent {
  enum class Kind : std::uint8_t { crash, restart, partition_start, partition_heal };
  Kind kind = Kind::crash;
  TimeUs at = 0;
  RobotId robot = kNoRobot;    ///< crash/restart
  std::uint32_t episode = 0;   ///< index into partitions() (partition_*) or crashes_of(robot) (crash/restart)
};
const char* to_string(FaultEvent::Kind k);

/// Counters, for reports.
struct FaultStats {
  std::uint64_t sends = 0;
  std::uint64_t copies_delivered = 0;  ///< deliveries scheduled, duplicates included
  std::uint64_t duplicates = 0;
  std::uint64_t held_back = 0;
  std::array<std::uint64_t, kDropReasonCount> dropped{};
  std::uint64_t total_dropped() const;
};

/// One directed link's own state (Gilbert-Elliott, queue, FIFO) and random stream.
struct LinkModel {
  SplitMix64 rng{0};
  bool bad = false;             ///< Gilbert-Elliott state
  TimeUs busy_until = 0;        ///< the link is serialising until then (capacity)
  TimeUs last_arrival = 0;      ///< latest arrival scheduled (FIFO)
};

/// The faulty network and fault schedule of one team. Not thread-safe: hosts with several threads
/// guard it with one mutex (every call is short and never blocks).
class FaultyNetwork {
 public:
  /// Throws std::invalid_argument with validate()'s message if the configuration is out of range.
  explicit FaultyNetwork(const FaultConfig& cfg);
  FaultyNetwork(const FaultConfig& cfg, std::uint64_t seed);

  const FaultConfig& config() const { return cfg_; }
  std::uint64_t seed() const { return seed_; }

  /// The fate of a message of `bytes` bytes sent from -> to at true time `now`. Sends on one link
  /// should come in non-decreasing `now` (capacity and FIFO assume it; earlier times are treated as
  /// the latest seen). from == to is a programming error (robots do not message themselves): dropped
  /// as a partition would not make sense, so it is delivered after the latency like any other.
  SendVerdict send(RobotId from, RobotId to, TimeUs now, std::size_t bytes);

  /// Is from -> to cut by a partition at true time t?
  bool cut(RobotId from, RobotId to, TimeUs t);
  /// Is the robot down (crashed, not yet restarted) at true time t?
  bool down(RobotId robot, TimeUs t);
  /// The robot's local clock reading at true time t, and its inverse for timers.
  TimeUs local_time(RobotId robot, TimeUs true_time) const { return clocks_[robot].local(true_time); }
  TimeUs true_time(RobotId robot, TimeUs local) const { return clocks_[robot].true_at(local); }
  const ClockModel& clock(RobotId robot) const { return clocks_[robot]; }

  /// Every crash, restart, partition start and heal in (after, until], in time order (ties: heals and
  /// restarts first, then robot order). Hosts call it with consecutive windows to drive the schedule.
  std::vector<FaultEvent> events(TimeUs after, TimeUs until);
  /// The episodes drawn so far (the schedule is drawn lazily, as far as any query has looked).
  const std::vector<PartitionEpisode>& partitions(TimeUs until);
  /// One robot's crashes, in time order (at least every one that starts at or before `until`).
  const std::vector<CrashEpisode>& crashes_of(RobotId robot, TimeUs until);
  /// Every robot's crashes starting at or before `until`, sorted by (down, robot).
  std::vector<CrashEpisode> crashes(TimeUs until);

  const FaultStats& stats() const { return stats_; }
  const LinkModel& link(RobotId from, RobotId to) const { return links_[from * kMaxRobots + to]; }

  /// The partition a shape makes of n robots, drawn from rng (exposed for tests and other hosts).
  static PartitionEpisode make_partition(PartitionShape shape, std::uint8_t robots, SplitMix64& rng);

 private:
  void extend_partitions(TimeUs t);
  void extend_crashes(RobotId robot, TimeUs t);
  TimeUs latency(LinkModel& link);
  bool lossy_until(TimeUs t) const { return t < cfg_.faults_until_us; }

  FaultConfig cfg_;
  std::uint64_t seed_;
  std::array<LinkModel, kMaxRobots * kMaxRobots> links_{};
  std::array<ClockModel, kMaxRobots> clocks_{};
  // Lazily drawn schedules, each from its own stream.
  // The schedule is drawn episode by episode; a cursor is where the next gap starts (the end of the
  // last episode drawn), kNever once faults_until has been reached.
  SplitMix64 partition_rng_{0};
  TimeUs partition_cursor_ = 0;
  std::vector<PartitionEpisode> partitions_;
  std::array<SplitMix64, kMaxRobots> crash_rng_{SplitMix64{0}, SplitMix64{0}, SplitMix64{0}, SplitMix64{0},
                                                SplitMix64{0}, SplitMix64{0}, SplitMix64{0}, SplitMix64{0},
                                                SplitMix64{0}, SplitMix64{0}, SplitMix64{0}, SplitMix64{0},
                                                SplitMix64{0}, SplitMix64{0}, SplitMix64{0}, SplitMix64{0}};
  std::array<TimeUs, kMaxRobots> crash_cursor_{};
  std::array<std::vector<CrashEpisode>, kMaxRobots> crashes_{};
  FaultStats stats_{};
};

/// Parses a millisecond range "LO..HI" (decimals allowed, e.g. "0.5..20"), or one value "N" (= N..N)
/// when `allow_single`, into microseconds. nullopt unless 0 <= LO <= HI <= max_ms and both parse
/// completely. The one parser of the project's --delay-ms style options (fuzzer, simulator, DDS).
std::optional<std::pair<TimeUs, TimeUs>> parse_ms_range(std::string_view text, double max_ms, bool allow_single = false);

/// A draw from Exp(mean), in microseconds (>= 0), from one uniform.
TimeUs exponential_us(SplitMix64& rng, double mean_us);
/// A stable 64-bit mix of a seed and a stream id (for deriving independent streams).
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream);

}  // namespace roleswap::fuzz
