// The fault model (see fault_model.hpp for the semantics of every field).
#include "roleswap/fuzz/fault_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace roleswap::fuzz {

const char* to_string(LatencyTail t) {
  switch (t) {
    case LatencyTail::exponential: return "exponential";
    case LatencyTail::pareto: return "pareto";
  }
  return "?";
}

const char* to_string(PartitionShape s) {
  switch (s) {
    case PartitionShape::isolate_one: return "isolate-one";
    case PartitionShape::majority_minority: return "majority-minority";
    case PartitionShape::majorities_ring: return "majorities-ring";
    case PartitionShape::bridge: return "bridge";
    case PartitionShape::one_way: return "one-way";
  }
  return "?";
}

const char* to_string(DropReason r) {
  switch (r) {
    case DropReason::none: return "none";
    case DropReason::loss: return "loss";
    case DropReason::burst: return "burst";
    case DropReason::partition: return "partition";
    case DropReason::crashed: return "crashed";
    case DropReason::queue_full: return "queue-full";
  }
  return "?";
}

const char* to_string(FaultEvent::Kind k) {
  switch (k) {
    case FaultEvent::Kind::crash: return "crash";
    case FaultEvent::Kind::restart: return "restart";
    case FaultEvent::Kind::partition_start: return "partition-start";
    case FaultEvent::Kind::partition_heal: return "partition-heal";
  }
  return "?";
}

std::uint64_t FaultStats::total_dropped() const {
  std::uint64_t n = 0;
  for (std::size_t i = 1; i < dropped.size(); ++i) n += dropped[i];
  return n;
}

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  SplitMix64 s(seed ^ (stream * 0xD1B54A32D192ED03ull));
  s.next();
  return s.next();
}

std::optional<std::pair<TimeUs, TimeUs>> parse_ms_range(std::string_view text, double max_ms, bool allow_single) {
  auto number = [max_ms](std::string_view t) -> std::optional<TimeUs> {
    // Digits, optionally one '.' and up to three more digits (microsecond resolution).
    if (t.empty() || t.size() > 16) return std::nullopt;
    std::int64_t whole = 0, frac = 0;
    int frac_digits = -1;
    for (char c : t) {
      if (c == '.') {
        if (frac_digits >= 0) return std::nullopt;
        frac_digits = 0;
        continue;
      }
      if (c < '0' || c > '9') return std::nullopt;
      if (frac_digits < 0) {
        whole = whole * 10 + (c - '0');
        if (whole > 1'000'000'000) return std::nullopt;
      } else if (++frac_digits <= 3) {
        frac = frac * 10 + (c - '0');
      } else {
        return std::nullopt;
      }
    }
    if (frac_digits == 0 || t.front() == '.') return std::nullopt;  // "5." and ".5" are typos
    for (int d = frac_digits < 0 ? 0 : frac_digits; d < 3; ++d) frac *= 10;
    const TimeUs us = whole * 1000 + frac;
    if (static_cast<double>(us) > max_ms * 1000.0) return std::nullopt;
    return us;
  };
  const auto dots = text.find("..");
  if (dots == std::string_view::npos) {
    if (!allow_single) return std::nullopt;
    const auto v = number(text);
    if (!v) return std::nullopt;
    return std::pair{*v, *v};
  }
  const auto lo = number(text.substr(0, dots)), hi = number(text.substr(dots + 2));
  if (!lo || !hi || *hi < *lo) return std::nullopt;
  return std::pair{*lo, *hi};
}

TimeUs exponential_us(SplitMix64& rng, double mean_us) {
  if (mean_us <= 0) {
    rng.next();  // keep the number of draws independent of the rate
    return 0;
  }
  const double u = rng.unit();  // [0, 1)
  const double x = -mean_us * std::log1p(-u);
  return x >= 9.0e15 ? static_cast<TimeUs>(9.0e15) : static_cast<TimeUs>(x);
}

// ---- FaultConfig --------------------------------------------------------------------------------

namespace {
constexpr TimeUs kSecond = 1'000'000;

bool in(double v, double lo, double hi) { return v >= lo && v <= hi; }  // false for NaN
bool in(TimeUs v, TimeUs lo, TimeUs hi) { return v >= lo && v <= hi; }

std::string fmt_double(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string fmt_time(TimeUs v) { return v == kNever ? std::string("never") : std::to_string(v) + "us"; }

std::string shapes_list(std::uint8_t mask) {
  std::string s;
  for (std::uint8_t i = 0; i < kPartitionShapeCount; ++i)
    if (mask & (1u << i)) {
      if (!s.empty()) s += ",";
      s += to_string(static_cast<PartitionShape>(i));
    }
  return s.empty() ? "none" : s;
}
}  // namespace

bool FaultConfig::any_fault() const {
  return loss > 0 || (bursty && p_good_to_bad > 0) || dup > 0 || reorder || max_queue_us > 0 ||
         partition_per_s > 0 || crash_per_s > 0 || max_clock_offset_us > 0 || max_drift_ppm > 0;
}

std::string FaultConfig::validate() const {
  if (robots < kMinRobots || robots > kMaxRobots) return "robots must be between 2 and 16";
  if (!in(min_delay_us, 0, 10 * kSecond)) return "min_delay_us must be in [0, 10 s]";
  if (!in(mean_extra_delay_us, 0, 10 * kSecond)) return "mean_extra_delay_us must be in [0, 10 s]";
  if (tail != LatencyTail::exponential && tail != LatencyTail::pareto) return "unknown latency tail";
  if (!(pareto_alpha > 1.0 && pareto_alpha <= 10.0)) return "pareto_alpha must be in (1, 10]";
  if (!in(max_delay_us, min_delay_us, 60 * kSecond)) return "max_delay_us must be in [min_delay_us, 60 s]";
  if (!in(jitter_us, 0, 60 * kSecond)) return "jitter_us must be in [0, 60 s]";
  if (!reorder && jitter_us != 0) return "jitter_us needs reorder on";
  if (!in(hold_back, 0.0, 1.0)) return "hold_back must be in [0, 1]";
  if (!in(hold_back_us, 0, 60 * kSecond)) return "hold_back_us must be in [0, 60 s]";
  if (!reorder && hold_back > 0) return "hold_back needs reorder on";
  if (!in(loss, 0.0, 1.0)) return "loss must be in [0, 1]";
  if (!in(p_good_to_bad, 0.0, 1.0)) return "p_good_to_bad must be in [0, 1]";
  if (!(p_bad_to_good > 0.0 && p_bad_to_good <= 1.0)) return "p_bad_to_good must be in (0, 1]";
  if (!in(loss_good, 0.0, 1.0) || !in(loss_bad, 0.0, 1.0)) return "loss_good and loss_bad must be in [0, 1]";
  if (!in(dup, 0.0, 1.0)) return "dup must be in [0, 1]";
  if (!in(dup_max_lag_us, 0, 60 * kSecond)) return "dup_max_lag_us must be in [0, 60 s]";
  if (bandwidth_bytes_per_s > 10'000'000'000ull) return "bandwidth_bytes_per_s must be 0 or in [1, 10^10]";
  if (!in(max_queue_us, 0, 60 * kSecond)) return "max_queue_us must be in [0, 60 s]";
  if (!in(partition_per_s, 0.0, 100.0)) return "partition_per_s must be in [0, 100]";
  if (!in(partition_mean_us, 1000, 600 * kSecond)) return "partition_mean_us must be in [1 ms, 600 s]";
  if (partition_per_s > 0 && (partition_shapes & kAllPartitionShapes) == 0)
    return "partitions are on but no partition shape is";
  if (partition_shapes & ~kAllPartitionShapes) return "unknown partition shape bit";
  if (!in(crash_per_s, 0.0, 100.0)) return "crash_per_s must be in [0, 100]";
  if (!in(crash_mean_downtime_us, 1000, 600 * kSecond)) return "crash_mean_downtime_us must be in [1 ms, 600 s]";
  if (!in(max_clock_offset_us, 0, 3600 * kSecond)) return "max_clock_offset_us must be in [0, 3600 s]";
  if (!in(max_drift_ppm, 0.0, 100000.0)) return "max_drift_ppm must be in [0, 100000]";
  if (faults_until_us < 0) return "faults_until_us must be >= 0";
  return {};
}

std::string FaultConfig::describe() const {
  std::string s;
  auto line = [&](const std::string& l) { s += l + "\n"; };
  line("seed " + std::to_string(seed) + ", robots " + std::to_string(robots));
  std::string lat = "latency: " + fmt_time(min_delay_us) + " + " + to_string(tail) + "(mean " +
                    fmt_time(mean_extra_delay_us);
  if (tail == LatencyTail::pareto) lat += ", alpha " + fmt_double(pareto_alpha);
  line(lat + "), at most " + fmt_time(max_delay_us));
  line(std::string("reordering: ") + (reorder ? "on, jitter " + fmt_time(jitter_us) : "off (FIFO links)"));
  if (hold_back > 0) line("hold back: " + fmt_double(hold_back) + " of messages by " + fmt_time(hold_back_us));
  line("loss: " + fmt_double(loss));
  if (bursty)
    line("bursty loss: on, good->bad " + fmt_double(p_good_to_bad) + ", bad->good " + fmt_double(p_bad_to_good) +
         ", loss good " + fmt_double(loss_good) + ", loss bad " + fmt_double(loss_bad));
  else
    line("bursty loss: off");
  line("duplication: " + fmt_double(dup) + (dup > 0 ? ", lag up to " + fmt_time(dup_max_lag_us) : std::string()));
  if (bandwidth_bytes_per_s > 0 || max_queue_us > 0)
    line("capacity: " + (bandwidth_bytes_per_s ? std::to_string(bandwidth_bytes_per_s) + " B/s" : std::string("unlimited")) +
         ", queue " + (max_queue_us ? "up to " + fmt_time(max_queue_us) : std::string("unbounded")));
  else
    line("capacity: unlimited");
  if (partition_per_s > 0)
    line("partitions: " + fmt_double(partition_per_s) + "/s, mean " + fmt_time(partition_mean_us) + ", shapes " +
         shapes_list(partition_shapes));
  else
    line("partitions: off");
  if (crash_per_s > 0)
    line("crashes: " + fmt_double(crash_per_s) + "/s per robot, mean downtime " + fmt_time(crash_mean_downtime_us));
  else
    line("crashes: off");
  line("clocks: offset up to " + fmt_time(max_clock_offset_us) + ", drift up to " + fmt_double(max_drift_ppm) + " ppm");
  line("faults until: " + fmt_time(faults_until_us));
  return s;
}

std::string FaultConfig::to_json() const {
  std::string s = "{";
  bool first = true;
  auto key = [&](const char* k) {
    if (!first) s += ",";
    first = false;
    s += "\"";
    s += k;
    s += "\":";
  };
  auto num = [&](const char* k, std::int64_t v) { key(k), s += std::to_string(v); };
  auto unum = [&](const char* k, std::uint64_t v) { key(k), s += std::to_string(v); };
  auto dbl = [&](const char* k, double v) { key(k), s += fmt_double(v); };
  auto boolean = [&](const char* k, bool v) { key(k), s += v ? "true" : "false"; };
  auto str = [&](const char* k, const std::string& v) { key(k), s += "\"" + v + "\""; };
  unum("seed", seed);
  num("robots", robots);
  num("min_delay_us", min_delay_us);
  num("mean_extra_delay_us", mean_extra_delay_us);
  str("tail", to_string(tail));
  dbl("pareto_alpha", pareto_alpha);
  num("max_delay_us", max_delay_us);
  boolean("reorder", reorder);
  num("jitter_us", jitter_us);
  if (hold_back > 0) {
    dbl("hold_back", hold_back);
    num("hold_back_us", hold_back_us);
  }
  dbl("loss", loss);
  boolean("bursty", bursty);
  dbl("p_good_to_bad", p_good_to_bad);
  dbl("p_bad_to_good", p_bad_to_good);
  dbl("loss_good", loss_good);
  dbl("loss_bad", loss_bad);
  dbl("dup", dup);
  num("dup_max_lag_us", dup_max_lag_us);
  unum("bandwidth_bytes_per_s", bandwidth_bytes_per_s);
  num("max_queue_us", max_queue_us);
  dbl("partition_per_s", partition_per_s);
  num("partition_mean_us", partition_mean_us);
  num("partition_shapes", partition_shapes);
  str("partition_shape_names", shapes_list(partition_shapes));
  dbl("crash_per_s", crash_per_s);
  num("crash_mean_downtime_us", crash_mean_downtime_us);
  num("max_clock_offset_us", max_clock_offset_us);
  dbl("max_drift_ppm", max_drift_ppm);
  num("faults_until_us", faults_until_us);
  return s + "}";
}

FaultConfig FaultConfig::swarm(std::uint64_t seed) {
  SplitMix64 rng(derive_seed(seed, 0x5A));
  const auto robots = static_cast<std::uint8_t>(kMinRobots + rng.below(kMaxRobots - kMinRobots + 1));
  return swarm(seed, robots);
}

FaultConfig FaultConfig::swarm(std::uint64_t seed, std::uint8_t robots) {
  // Every value is drawn whether or not its kind is switched on, in a fixed order, so that the
  // rates of one seed do not shift when another kind's switch differs.
  SplitMix64 rng(derive_seed(seed, 0x5B));
  auto coin = [&] { return (rng.next() >> 63) != 0; };
  auto between = [&](TimeUs lo, TimeUs hi) { return lo + static_cast<TimeUs>(rng.below(static_cast<std::uint64_t>(hi - lo + 1))); };
  FaultConfig c;
  c.seed = seed;
  c.robots = robots;
  c.min_delay_us = between(100, 5'000);
  c.mean_extra_delay_us = between(0, 20'000);
  c.tail = coin() ? LatencyTail::pareto : LatencyTail::exponential;
  c.pareto_alpha = 1.1 + 2.0 * rng.unit();
  c.max_delay_us = between(200'000, 1'000'000);
  const bool reorder = coin();
  const TimeUs jitter = between(0, 20'000);
  const bool lossy = coin();
  const double loss = 0.5 * rng.unit();
  const bool bursty = coin();
  const double p_gb = 0.001 + 0.1 * rng.unit();
  const double p_bg = 0.05 + 0.5 * rng.unit();
  const double loss_bad = 0.5 + 0.5 * rng.unit();
  const bool dups = coin();
  const double dup = 0.3 * rng.unit();
  const TimeUs dup_lag = between(0, 500'000);
  const bool capacity = coin();
  const auto bandwidth = static_cast<std::uint64_t>(between(10'000, 1'000'000));
  const TimeUs queue = between(10'000, 200'000);
  const bool partitions = coin();
  const double partition_rate = 0.05 + 2.0 * rng.unit();
  const TimeUs partition_mean = between(50'000, 2'000'000);
  const auto shapes = static_cast<std::uint8_t>(1 + rng.below(kAllPartitionShapes));
  const bool crashes = coin();
  const double crash_rate = 0.01 + 0.5 * rng.unit();
  const TimeUs downtime = between(10'000, 1'000'000);
  const bool clocks = coin();
  const TimeUs offset = between(0, 1'000'000);
  const double drift = 1000.0 * rng.unit();

  c.reorder = reorder;
  c.jitter_us = reorder ? jitter : 0;
  c.loss = lossy ? loss : 0.0;
  c.bursty = bursty;
  c.p_good_to_bad = bursty ? p_gb : 0.0;
  c.p_bad_to_good = p_bg;
  c.loss_good = 0.0;
  c.loss_bad = loss_bad;
  c.dup = dups ? dup : 0.0;
  c.dup_max_lag_us = dup_lag;
  c.bandwidth_bytes_per_s = capacity ? bandwidth : 0;
  c.max_queue_us = capacity ? queue : 0;
  c.partition_per_s = partitions ? partition_rate : 0.0;
  c.partition_mean_us = partition_mean;
  c.partition_shapes = shapes;
  c.crash_per_s = crashes ? crash_rate : 0.0;
  c.crash_mean_downtime_us = downtime;
  c.max_clock_offset_us = clocks ? offset : 0;
  c.max_drift_ppm = clocks ? drift : 0.0;
  return c;
}

// ---- clocks -------------------------------------------------------------------------------------

TimeUs ClockModel::local(TimeUs t) const {
  if (t == kNever) return kNever;
  __extension__ typedef __int128 i128;
  const i128 drift = static_cast<i128>(t) * drift_ppb;
  // Floor division, so that the mapping is monotone across zero too.
  i128 q = drift / 1'000'000'000;
  if (drift % 1'000'000'000 < 0) q -= 1;
  return static_cast<TimeUs>(static_cast<i128>(t) + offset_us + q);
}

TimeUs ClockModel::true_at(TimeUs local_time) const {
  if (local_time >= kNever / 4) return kNever;
  __extension__ typedef __int128 i128;
  auto t = static_cast<TimeUs>((static_cast<i128>(local_time) - offset_us) * 1'000'000'000 /
                               (1'000'000'000 + static_cast<i128>(drift_ppb)));
  while (local(t) < local_time) ++t;
  while (local(t - 1) >= local_time) --t;
  return t;
}

// ---- partitions ---------------------------------------------------------------------------------

namespace {
void shuffle(std::array<RobotId, kMaxRobots>& order, std::uint8_t n, SplitMix64& rng) {
  for (std::uint8_t i = 0; i < n; ++i) order[i] = i;
  for (std::uint8_t i = n; i > 1; --i) {
    const auto j = static_cast<std::uint8_t>(rng.below(i));
    std::swap(order[i - 1], order[j]);
  }
}
void cut_between(PartitionEpisode& p, std::uint16_t a, std::uint16_t b, std::uint8_t n) {
  for (RobotId x = 0; x < n; ++x)
    for (RobotId y = 0; y < n; ++y)
      if (((a >> x) & 1u) && ((b >> y) & 1u)) {
        p.cut[x] = static_cast<std::uint16_t>(p.cut[x] | (1u << y));
        p.cut[y] = static_cast<std::uint16_t>(p.cut[y] | (1u << x));
      }
}
}  // namespace

PartitionEpisode FaultyNetwork::make_partition(PartitionShape shape, std::uint8_t n, SplitMix64& rng) {
  PartitionEpisode p;
  std::array<RobotId, kMaxRobots> order{};
  shuffle(order, n, rng);  // always drawn, so that every shape consumes the same randomness first
  const auto all = static_cast<std::uint16_t>((1u << n) - 1u);
  const bool flip = (rng.next() >> 63) != 0;
  if ((shape == PartitionShape::majorities_ring && n < 4) || (shape == PartitionShape::bridge && n < 3))
    shape = PartitionShape::isolate_one;  // too few robots for the shape to differ from isolation
  p.shape = shape;
  switch (shape) {
    case PartitionShape::isolate_one: {
      const RobotId v = order[0];
      cut_between(p, static_cast<std::uint16_t>(1u << v), static_cast<std::uint16_t>(all & ~(1u << v)), n);
      break;
    }
    case PartitionShape::majority_minority: {
      const std::uint8_t minority = std::max<std::uint8_t>(1, static_cast<std::uint8_t>((n - 1) / 2));
      std::uint16_t small = 0;
      for (std::uint8_t i = 0; i < minority; ++i) small = static_cast<std::uint16_t>(small | (1u << order[i]));
      cut_between(p, small, static_cast<std::uint16_t>(all & ~small), n);
      break;
    }
    case PartitionShape::majorities_ring: {
      // Robots on a ring in shuffled order; each sees itself and its k nearest on either side, a
      // majority (2k+1 > n/2), but no two see the same set.
      const int majority = n / 2 + 1;
      const int k = majority / 2;  // 2k+1 >= majority
      std::array<int, kMaxRobots> pos{};
      for (int i = 0; i < n; ++i) pos[order[static_cast<std::size_t>(i)]] = i;
      for (RobotId x = 0; x < n; ++x)
        for (RobotId y = 0; y < n; ++y) {
          int d = pos[x] - pos[y];
          if (d < 0) d = -d;
          d = std::min(d, n - d);
          if (d > k) p.cut[x] = static_cast<std::uint16_t>(p.cut[x] | (1u << y));
        }
      break;
    }
    case PartitionShape::bridge: {
      const RobotId b = order[0];
      std::uint16_t left = 0, right = 0;
      for (std::uint8_t i = 1; i < n; ++i) {
        if (i <= (n - 1) / 2) left = static_cast<std::uint16_t>(left | (1u << order[i]));
        else right = static_cast<std::uint16_t>(right | (1u << order[i]));
      }
      (void)b;
      cut_between(p, left, right, n);
      break;
    }
    case PartitionShape::one_way: {
      const RobotId v = order[0];
      for (RobotId o = 0; o < n; ++o) {
        if (o == v) continue;
        if (flip) p.cut[v] = static_cast<std::uint16_t>(p.cut[v] | (1u << o));  // nobody hears v
        else p.cut[o] = static_cast<std::uint16_t>(p.cut[o] | (1u << v));       // v hears nobody
      }
      break;
    }
  }
  return p;
}

// ---- the network --------------------------------------------------------------------------------

FaultyNetwork::FaultyNetwork(const FaultConfig& cfg) : FaultyNetwork(cfg, cfg.seed) {}

FaultyNetwork::FaultyNetwork(const FaultConfig& cfg, std::uint64_t seed) : cfg_(cfg), seed_(seed) {
  const std::string err = cfg_.validate();
  if (!err.empty()) throw std::invalid_argument("fault model: " + err);
  for (std::size_t from = 0; from < kMaxRobots; ++from)
    for (std::size_t to = 0; to < kMaxRobots; ++to)
      links_[from * kMaxRobots + to].rng = SplitMix64(derive_seed(seed, 0x1000 + from * kMaxRobots + to));
  SplitMix64 clock_rng(derive_seed(seed, 2));
  for (auto& c : clocks_) {
    const std::uint64_t u_off = clock_rng.next();
    const std::uint64_t u_drift = clock_rng.next();
    if (cfg_.max_clock_offset_us > 0) {
      const auto span = static_cast<std::uint64_t>(2 * cfg_.max_clock_offset_us + 1);
      c.offset_us = static_cast<TimeUs>(SplitMix64(u_off).below(span)) - cfg_.max_clock_offset_us;
    }
    if (cfg_.max_drift_ppm > 0) {
      const double unit = static_cast<double>(u_drift >> 11) * 0x1.0p-53;  // [0, 1)
      c.drift_ppb = static_cast<std::int64_t>((2.0 * unit - 1.0) * cfg_.max_drift_ppm * 1000.0);
    }
  }
  partition_rng_ = SplitMix64(derive_seed(seed, 1));
  for (std::size_t r = 0; r < kMaxRobots; ++r) crash_rng_[r] = SplitMix64(derive_seed(seed, 0x100 + r));
  if (cfg_.partition_per_s <= 0) partition_cursor_ = kNever;
  for (std::size_t r = 0; r < kMaxRobots; ++r)
    crash_cursor_[r] = (cfg_.crash_per_s <= 0 || r >= cfg_.robots) ? kNever : 0;
}

void FaultyNetwork::extend_partitions(TimeUs t) {
  while (partition_cursor_ != kNever && partition_cursor_ <= t) {
    const TimeUs gap = exponential_us(partition_rng_, 1e6 / cfg_.partition_per_s);
    const TimeUs length = std::max<TimeUs>(1000, exponential_us(partition_rng_, static_cast<double>(cfg_.partition_mean_us)));
    const auto shape_pick = partition_rng_.next();
    SplitMix64 shape_rng(partition_rng_.next());
    const TimeUs start = partition_cursor_ + gap;
    if (start >= cfg_.faults_until_us || start >= kNever / 4) {
      partition_cursor_ = kNever;
      break;
    }
    // Pick one of the enabled shapes uniformly.
    int enabled = 0;
    for (std::uint8_t i = 0; i < kPartitionShapeCount; ++i) enabled += (cfg_.partition_shapes >> i) & 1;
    auto nth = static_cast<int>(SplitMix64(shape_pick).below(static_cast<std::uint64_t>(enabled)));
    std::uint8_t shape = 0;
    for (; shape < kPartitionShapeCount; ++shape)
      if (((cfg_.partition_shapes >> shape) & 1) && nth-- == 0) break;
    PartitionEpisode p = make_partition(static_cast<PartitionShape>(shape), cfg_.robots, shape_rng);
    p.start = start;
    p.end = std::min(start + length, cfg_.faults_until_us);
    partitions_.push_back(p);
    partition_cursor_ = p.end;
  }
}

void FaultyNetwork::extend_crashes(RobotId r, TimeUs t) {
  TimeUs& cursor = crash_cursor_[r];
  SplitMix64& rng = crash_rng_[r];
  while (cursor != kNever && cursor <= t) {
    const TimeUs gap = exponential_us(rng, 1e6 / cfg_.crash_per_s);
    const TimeUs downtime = std::max<TimeUs>(1000, exponential_us(rng, static_cast<double>(cfg_.crash_mean_downtime_us)));
    const TimeUs down_at = cursor + gap;
    if (down_at >= cfg_.faults_until_us || down_at >= kNever / 4) {
      cursor = kNever;
      break;
    }
    const CrashEpisode c{r, down_at, std::min(down_at + downtime, cfg_.faults_until_us)};
    crashes_[r].push_back(c);
    cursor = c.up;
  }
}

const std::vector<PartitionEpisode>& FaultyNetwork::partitions(TimeUs until) {
  extend_partitions(until);
  return partitions_;
}

const std::vector<CrashEpisode>& FaultyNetwork::crashes_of(RobotId robot, TimeUs until) {
  extend_crashes(robot, until);
  return crashes_[robot];
}

std::vector<CrashEpisode> FaultyNetwork::crashes(TimeUs until) {
  std::vector<CrashEpisode> all;
  for (RobotId r = 0; r < cfg_.robots; ++r)
    for (const CrashEpisode& c : crashes_of(r, until))
      if (c.down <= until) all.push_back(c);
  std::sort(all.begin(), all.end(), [](const CrashEpisode& a, const CrashEpisode& b) {
    return a.down != b.down ? a.down < b.down : a.robot < b.robot;
  });
  return all;
}

bool FaultyNetwork::cut(RobotId from, RobotId to, TimeUs t) {
  if (partition_cursor_ == kNever && partitions_.empty()) return false;
  extend_partitions(t);
  // The last episode starting at or before t.
  auto it = std::upper_bound(partitions_.begin(), partitions_.end(), t,
                             [](TimeUs v, const PartitionEpisode& p) { return v < p.start; });
  if (it == partitions_.begin()) return false;
  --it;
  return t < it->end && it->cuts(from, to);
}

bool FaultyNetwork::down(RobotId robot, TimeUs t) {
  if (crash_cursor_[robot] == kNever && crashes_[robot].empty()) return false;
  extend_crashes(robot, t);
  const auto& list = crashes_[robot];
  auto it = std::upper_bound(list.begin(), list.end(), t, [](TimeUs v, const CrashEpisode& c) { return v < c.down; });
  if (it == list.begin()) return false;
  --it;
  return t < it->up;
}

std::vector<FaultEvent> FaultyNetwork::events(TimeUs after, TimeUs until) {
  std::vector<FaultEvent> ev;
  extend_partitions(until);
  for (std::uint32_t i = 0; i < partitions_.size(); ++i) {
    const PartitionEpisode& p = partitions_[i];
    if (p.start > after && p.start <= until) ev.push_back({FaultEvent::Kind::partition_start, p.start, kNoRobot, i});
    if (p.end > after && p.end <= until) ev.push_back({FaultEvent::Kind::partition_heal, p.end, kNoRobot, i});
  }
  for (RobotId r = 0; r < cfg_.robots; ++r) {
    const auto& list = crashes_of(r, until);
    for (std::uint32_t i = 0; i < list.size(); ++i) {
      if (list[i].down > after && list[i].down <= until) ev.push_back({FaultEvent::Kind::crash, list[i].down, r, i});
      if (list[i].up > after && list[i].up <= until) ev.push_back({FaultEvent::Kind::restart, list[i].up, r, i});
    }
  }
  auto rank = [](FaultEvent::Kind k) {
    switch (k) {
      case FaultEvent::Kind::partition_heal: return 0;
      case FaultEvent::Kind::restart: return 1;
      case FaultEvent::Kind::crash: return 2;
      case FaultEvent::Kind::partition_start: return 3;
    }
    return 4;
  };
  std::sort(ev.begin(), ev.end(), [&](const FaultEvent& a, const FaultEvent& b) {
    if (a.at != b.at) return a.at < b.at;
    if (rank(a.kind) != rank(b.kind)) return rank(a.kind) < rank(b.kind);
    return a.robot < b.robot;
  });
  return ev;
}

TimeUs FaultyNetwork::latency(LinkModel& link) {
  const double u = link.rng.unit();
  double extra = 0;
  const auto mean = static_cast<double>(cfg_.mean_extra_delay_us);
  if (mean > 0) {
    if (cfg_.tail == LatencyTail::exponential) {
      extra = -mean * std::log1p(-u);
    } else {
      // Pareto with shape alpha and the same mean: scale xm = mean (alpha-1)/alpha, X = xm / U^(1/alpha).
      const double a = cfg_.pareto_alpha;
      const double xm = mean * (a - 1.0) / a;
      extra = xm / std::pow(1.0 - u, 1.0 / a);  // 1-u in (0, 1]
    }
  }
  const double total = static_cast<double>(cfg_.min_delay_us) + extra;
  const auto cap = static_cast<double>(cfg_.max_delay_us);
  return static_cast<TimeUs>(total < cap ? total : cap);
}

SendVerdict FaultyNetwork::send(RobotId from, RobotId to, TimeUs now, std::size_t bytes) {
  SendVerdict v;
  ++stats_.sends;
  if (from >= cfg_.robots || to >= cfg_.robots) {
    v.dropped = DropReason::partition;  // not a link of this team
    ++stats_.dropped[static_cast<std::size_t>(v.dropped)];
    return v;
  }
  LinkModel& link = links_[from * kMaxRobots + to];
  // A fixed number of draws per send, so that a link's later decisions do not depend on how earlier
  // ones came out (a changed partition schedule does not shift the loss pattern).
  const double u_transition = link.rng.unit();
  const double u_burst = link.rng.unit();
  const double u_loss = link.rng.unit();
  const TimeUs base_latency = latency(link);
  const std::uint64_t u_jitter = link.rng.next();
  std::array<double, kMaxCopies - 1> u_dup{};
  std::array<std::uint64_t, kMaxCopies - 1> u_lag{};
  for (std::size_t k = 0; k + 1 < kMaxCopies; ++k) {
    u_dup[k] = link.rng.unit();
    u_lag[k] = link.rng.next();
  }

  const bool faulty = lossy_until(now);
  if (cfg_.bursty) {
    if (link.bad) {
      if (u_transition < cfg_.p_bad_to_good) link.bad = false;
    } else if (u_transition < cfg_.p_good_to_bad) {
      link.bad = true;
    }
  }
  auto drop = [&](DropReason r) {
    v.dropped = r;
    ++stats_.dropped[static_cast<std::size_t>(r)];
    return v;
  };
  if (down(from, now)) return drop(DropReason::crashed);
  if (cut(from, to, now)) return drop(DropReason::partition);
  if (faulty && cfg_.bursty && u_burst < (link.bad ? cfg_.loss_bad : cfg_.loss_good)) return drop(DropReason::burst);
  if (faulty && u_loss < cfg_.loss) return drop(DropReason::loss);

  // Capacity: the link serialises one message after another; a queue longer than max_queue drops.
  TimeUs depart = now;
  if (cfg_.bandwidth_bytes_per_s > 0) {
    const auto tx = static_cast<TimeUs>((static_cast<std::uint64_t>(bytes) * 1'000'000 + cfg_.bandwidth_bytes_per_s - 1) /
                                        cfg_.bandwidth_bytes_per_s);
    const TimeUs start = std::max(now, link.busy_until);
    if (faulty && cfg_.max_queue_us > 0 && start - now > cfg_.max_queue_us) return drop(DropReason::queue_full);
    depart = start + tx;
    link.busy_until = depart;
  }
  TimeUs arrival = depart + base_latency;
  if (cfg_.reorder) {
    SplitMix64 jitter(u_jitter);
    if (cfg_.jitter_us > 0) arrival += static_cast<TimeUs>(jitter.below(static_cast<std::uint64_t>(cfg_.jitter_us) + 1));
    if (cfg_.hold_back > 0 && jitter.unit() < cfg_.hold_back) {
      arrival += cfg_.hold_back_us;
      v.held_back = true;
    }
  } else {
    arrival = std::max(arrival, link.last_arrival);
  }
  if (down(to, arrival)) return drop(DropReason::crashed);
  if (cut(from, to, arrival)) return drop(DropReason::partition);
  link.last_arrival = std::max(link.last_arrival, arrival);
  if (v.held_back) ++stats_.held_back;
  v.arrival[0] = arrival;
  v.copies = 1;
  // Duplicates: replays of this packet, each some time after the previous copy. A copy that would
  // land in a partition or on a crashed receiver is simply not made.
  if (faulty && cfg_.dup > 0) {
    TimeUs prev = arrival;
    for (std::size_t k = 0; k + 1 < kMaxCopies && u_dup[k] < cfg_.dup; ++k) {
      const TimeUs at = prev + static_cast<TimeUs>(SplitMix64(u_lag[k]).below(static_cast<std::uint64_t>(cfg_.dup_max_lag_us) + 1));
      prev = at;
      if (down(to, at) || cut(from, to, at)) continue;
      v.arrival[v.copies++] = at;
      ++stats_.duplicates;
    }
  }
  stats_.copies_delivered += v.copies;
  return v;
}

}  // namespace roleswap::fuzz
