// The explicit-state search over a Cluster: breadth-first (shortest traces), depth-first or seeded
// random walks; a visited set of 64-bit fingerprints (Cluster::fingerprint; whole states in exact mode); safety
// properties on every state and transition; liveness (L1, L2) on the explored graph by fair-SCC
// analysis under strong fairness of every delivery and timer (Emerson-Lei refinement).
#pragma once

#include <absl/container/flat_hash_map.h>
#include <absl/container/flat_hash_set.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>
#include <tbb/task_arena.h>
#include <xxhash.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "roleswap/model/cluster.hpp"
#include "roleswap/model/properties.hpp"

namespace roleswap::model {

enum class SearchKind : std::uint8_t { bfs, dfs, random };
inline const char* to_string(SearchKind k) {
  switch (k) {
    case SearchKind::bfs: return "bfs";
    case SearchKind::dfs: return "dfs";
    case SearchKind::random: return "random";
  }
  return "?";
}

enum class Verdict : std::uint8_t { holds, violated, incomplete, unchecked };
inline const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::holds: return "holds";
    case Verdict::violated: return "violated";
    case Verdict::incomplete: return "incomplete";
    case Verdict::unchecked: return "unchecked";
  }
  return "?";
}

struct SearchOptions {
  SearchKind search = SearchKind::bfs;
  bool exact = false;              ///< store whole states (no fingerprint collisions possible)
  bool liveness = true;            ///< check L1 and L2 (needs the graph: state ids and edges)
  bool check_determinism = false;  ///< re-execute every transition and compare
  std::uint64_t max_states = 0;    ///< 0 = unlimited; reaching it ends in "incomplete"
  /// Breadth-first search only: states this many steps from the initial one are checked but not
  /// expanded (0 = unlimited); a reached bound ends in "incomplete", with every execution of up to
  /// this many steps checked (SearchResult::checked_depth).
  std::uint32_t max_depth = 0;
  std::uint64_t max_memory_bytes = 0;  ///< 0 = unlimited; reaching it ends in "incomplete"
  /// Breadth-first search: a directory for the frontier beyond `frontier_memory_bytes` (empty: the
  /// frontier stays in memory). The spilled part does not count against max_memory_bytes.
  std::string spill_dir;
  std::uint64_t frontier_memory_bytes = std::uint64_t{1} << 30;
  std::size_t frontier_chunk_bytes = std::size_t{4} << 20;  ///< the frontier's unit (smaller in tests of spilling)
  std::uint64_t seed = 1;          ///< random walks
  std::uint64_t walks = 10'000;
  std::uint32_t walk_length = 400;
  bool progress = false;           ///< a progress line on stderr every second
  bool stop_at_first = false;      ///< end the search at the first safety violation (BFS: a shortest one)
  /// Compaction: the visited set is 8-byte fingerprints only (no parent log, no graph, so no liveness);
  /// a violation's trace is rebuilt by a second search that logs parents and stops once it has met
  /// every violation the first one found (the search order is deterministic, so it meets the same ones).
  bool compact = false;
  /// Serve deliveries, timers, initiations, drops and duplications from the cache of local steps
  /// where the cluster allows it (Cluster::apply_cached). Off only to compare the two paths.
  bool step_cache = true;
  /// Threads that expand breadth-first states in parallel (1 = sequential; other searches always run
  /// on one). The result (states, order, counts, traces) is the same for any number.
  std::size_t workers = 1;
};

/// A path from the initial state as action indices (the n-th enabled action, in for_each_action
/// order, of the state reached so far). For a lasso, the steps from cycle_start on repeat forever.
struct Path {
  std::vector<std::uint16_t> steps;
  std::size_t cycle_start = SIZE_MAX;
};

struct PropertyOutcome {
  Property property{};
  Verdict verdict = Verdict::holds;
  std::string note;
  std::optional<Path> witness;  ///< violations: the (shortest, under BFS) counterexample
};

struct SearchResult {
  Verdict verdict = Verdict::holds;
  bool complete = false;
  std::uint64_t states = 0;
  std::uint64_t transitions = 0;
  std::uint64_t blocked = 0;  ///< steps that waited on a full link (channel bound)
  std::uint64_t depth = 0;
  bool depth_saturated = false;  ///< some state lies deeper than the frontier records count (depth is a lower bound)
  double seconds = 0;
  double cpu_seconds = 0;             ///< CPU time of the search (the machine may be shared)
  double states_per_second = 0;
  double states_per_cpu_second = 0;
  double trace_rebuild_seconds = 0;   ///< compaction: the second search that rebuilt traces
  std::uint64_t trace_rebuild_states = 0;
  double visited_bytes = 0;       ///< memory of the visited set
  double bytes_per_state = 0;     ///< visited set bytes / states
  double trace_bytes_per_state = 0;  ///< parent log bytes / states (0 in compaction mode)
  std::uint64_t peak_frontier = 0;         ///< frontier bytes in memory, at most
  std::uint64_t peak_spilled_bytes = 0;    ///< frontier bytes in the spill file, at most
  std::string spill_error;                 ///< why spilling stopped, if it did
  std::uint64_t peak_memory_bytes = 0;  ///< process peak RSS
  double collision_probability = 0;  ///< chance that a fingerprint collision hid a state (0 in exact mode)
  std::uint64_t edges = 0;
  std::uint64_t cached_steps = 0;       ///< transitions served by the cache of local steps
  std::uint64_t step_cache_misses = 0;  ///< ... that ran the node code to fill it
  std::vector<PropertyOutcome> properties;
  std::string stop_reason;
  /// Breadth-first search: states found at each depth (layers[d]: the states d steps from the initial
  /// one, at least, by a shortest path), so that an incomplete run shows how the space grows.
  std::vector<std::uint64_t> layers;
  /// Breadth-first search: every state at most this many steps from the initial one was found and
  /// checked (S1, S2), and every state fewer steps away was expanded (S3 on its steps, deadlock): a
  /// bounded check of every execution of up to checked_depth steps, also when the run is incomplete.
  /// (Under --collect-inert or --symmetry, steps of the reduced graph.) -1: not a breadth-first run.
  std::int64_t checked_depth = -1;

  const PropertyOutcome* find(Property p) const {
    for (const auto& o : properties)
      if (o.property == p) return &o;
    return nullptr;
  }
};

inline std::uint64_t peak_rss_bytes() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  std::uint64_t kb = 0;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "VmHWM: %lu kB", &kb) == 1) break;
  std::fclose(f);
  return kb * 1024;
}

namespace detail {

inline double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Zeroed memory for big tables: mmap'ed and advised into huge pages (random probes into a table of
/// hundreds of MB otherwise miss the TLB on almost every lookup, which costs a lot under a hypervisor).
inline void* table_alloc(std::size_t bytes) {
  if (bytes < (std::size_t{2} << 20)) return std::calloc(bytes, 1);
  void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) return nullptr;
  madvise(p, bytes, MADV_HUGEPAGE);
  return p;
}
inline void table_free(void* p, std::size_t bytes) {
  if (!p) return;
  if (bytes < (std::size_t{2} << 20)) std::free(p);
  else munmap(p, bytes);
}

/// Asks for the cache line at p. Not __builtin_prefetch: GCC 12 finds the wrapper that calls it free of
/// side effects and deletes the call (the table's prefetches were absent from the binary).
inline void prefetch_line(const void* p) {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(p)));
#else
  __builtin_prefetch(p, 0, 3);
  asm volatile("" : : "r"(p));
#endif
}

/// A set of 64-bit fingerprints (optionally each with a 32-bit state id): open addressing over
/// buckets of eight slots (one cache line), probed bucket by bucket, kept at most 90 % full and grown
/// by half, so that it never uses more than 8 / 0.6 = 13.3 bytes per fingerprint (plus 4 for an id).
/// Fingerprint 0 marks an empty slot; a state whose fingerprint is 0 is stored as 1 (a collision
/// like any other, within the reported probability).
class FingerprintTable {
 public:
  explicit FingerprintTable(bool with_ids) : with_ids_(with_ids) { rebuild(64); }
  ~FingerprintTable() {
    table_free(slots_, buckets_ * 8 * sizeof(std::uint64_t));
    if (ids_) table_free(ids_, buckets_ * 8 * sizeof(std::uint32_t));
  }
  FingerprintTable(const FingerprintTable&) = delete;
  FingerprintTable& operator=(const FingerprintTable&) = delete;

  void reserve(std::size_t n) {
    const auto buckets = static_cast<std::size_t>(static_cast<double>(n) / (kMaxLoad * 8)) + 1;
    if (buckets > buckets_) rebuild(buckets);
  }
  void prefetch(std::uint64_t fp) const { prefetch_line(slots_ + 8 * bucket(fix(fp))); }
  /// {id, inserted}: the stored id when present, else `next_id` (stored).
  std::pair<std::uint32_t, bool> insert(std::uint64_t fp, std::uint32_t next_id) {
    if (count_ >= limit_) rebuild(buckets_ + buckets_ / 2);
    fp = fix(fp);
    std::size_t b = bucket(fp);
    for (;;) {
      std::uint64_t* s = slots_ + 8 * b;
      for (std::size_t k = 0; k < 8; ++k) {
        if (s[k] == fp) return {with_ids_ ? ids_[8 * b + k] : 0u, false};
        if (s[k] == 0) {
          s[k] = fp;
          if (with_ids_) ids_[8 * b + k] = next_id;
          ++count_;
          return {next_id, true};
        }
      }
      if (++b == buckets_) b = 0;
    }
  }
  std::size_t size() const { return count_; }
  std::size_t memory_bytes() const { return buckets_ * 8 * (sizeof(std::uint64_t) + (with_ids_ ? sizeof(std::uint32_t) : 0)); }

 private:
  static constexpr double kMaxLoad = 0.9;
  static std::uint64_t fix(std::uint64_t fp) { return fp == 0 ? 1 : fp; }
  std::size_t bucket(std::uint64_t fp) const {
    __extension__ using u128 = unsigned __int128;  // the high half of fp * buckets: a uniform bucket
    return static_cast<std::size_t>((static_cast<u128>(fp) * buckets_) >> 64);
  }
  void rebuild(std::size_t buckets) {
    auto* slots = static_cast<std::uint64_t*>(table_alloc(buckets * 8 * sizeof(std::uint64_t)));
    auto* ids = with_ids_ ? static_cast<std::uint32_t*>(table_alloc(buckets * 8 * sizeof(std::uint32_t))) : nullptr;
    if (!slots || (with_ids_ && !ids)) throw std::bad_alloc();
    std::uint64_t* old = slots_;
    std::uint32_t* old_ids = ids_;
    const std::size_t old_n = buckets_ * 8;
    slots_ = slots;
    ids_ = ids;
    buckets_ = buckets;
    limit_ = static_cast<std::size_t>(kMaxLoad * static_cast<double>(buckets * 8));
    count_ = 0;
    for (std::size_t i = 0; i < old_n; ++i)
      if (old[i]) insert(old[i], old_ids ? old_ids[i] : 0);
    table_free(old, old_n * sizeof(std::uint64_t));
    table_free(old_ids, old_n * sizeof(std::uint32_t));
  }
  bool with_ids_;
  std::uint64_t* slots_ = nullptr;
  std::uint32_t* ids_ = nullptr;
  std::size_t buckets_ = 0, count_ = 0, limit_ = 0;
};

/// The visited set: fingerprints only, fingerprints with state ids (liveness), or whole states.
class Visited {
 public:
  enum class Mode { fingerprints, fingerprint_ids, exact };
  explicit Visited(Mode m) : mode_(m), fps_(m == Mode::fingerprint_ids) {}
  Mode mode() const { return mode_; }
  void reserve(std::size_t n) {
    if (mode_ != Mode::exact) fps_.reserve(n);
  }
  void prefetch(std::uint64_t fp) const {
    if (mode_ != Mode::exact) fps_.prefetch(fp);
  }

  /// Inserts; returns {id of the state, whether it is new}. `next_id` is the id a new state gets.
  std::pair<std::uint32_t, bool> insert(const std::uint8_t* bytes, std::size_t len, std::uint64_t fp,
                                        std::uint32_t next_id) {
    if (mode_ != Mode::exact) return fps_.insert(fp, next_id);
    const std::string_view key(reinterpret_cast<const char*>(bytes), len);
    auto it = exact_.find(key);
    if (it != exact_.end()) return {it->second, false};
    exact_.emplace(store(key), next_id);
    return {next_id, true};
  }
  std::size_t memory_bytes() const {
    if (mode_ != Mode::exact) return fps_.memory_bytes();
    return exact_.capacity() * (sizeof(std::pair<std::string_view, std::uint32_t>) + 1) + arena_bytes_;
  }

 private:
  std::string_view store(std::string_view key) {
    constexpr std::size_t kChunk = 1 << 20;
    if (chunks_.empty() || used_ + key.size() > kChunk) {
      chunks_.emplace_back(new char[kChunk]);
      used_ = 0;
      arena_bytes_ += kChunk;
    }
    char* p = chunks_.back().get() + used_;
    std::memcpy(p, key.data(), key.size());
    used_ += key.size();
    return {p, key.size()};
  }

  Mode mode_;
  FingerprintTable fps_;
  absl::flat_hash_map<std::string_view, std::uint32_t> exact_;
  std::vector<std::unique_ptr<char[]>> chunks_;
  std::size_t used_ = 0;
  std::size_t arena_bytes_ = 0;
};

/// The breadth-first frontier: a FIFO of variable-length records in 4 MB chunks, each freed as soon as
/// it has been read (so a level's memory goes as the next one grows). With spill_to(), chunks beyond a
/// memory budget go to a file in order and come back when the reader reaches them, as TLC keeps its
/// queue on disk: a big search's frontier is ten times its visited set (about 150 bytes per state
/// against 13). The order is front_ (being read), then the file's chunks, then back_ (being written).
class RecordQueue {
 public:
  /// `chunk_bytes`: at least a record's longest (kLengthMask); 4 MB by default, smaller in tests.
  explicit RecordQueue(std::size_t chunk_bytes = kDefaultChunk) : chunk_(std::max<std::size_t>(chunk_bytes, kLengthMask + 1)) {}
  RecordQueue(const RecordQueue&) = delete;
  RecordQueue& operator=(const RecordQueue&) = delete;
  ~RecordQueue() {
    if (fd_ >= 0) ::close(fd_);
  }
  /// Spill beyond `memory_bytes` (at least two chunks) to an unlinked temporary file in `dir`.
  /// Returns an error text, empty on success.
  std::string spill_to(const std::string& dir, std::size_t memory_bytes) {
    std::string path = dir + "/roleswap-frontier-XXXXXX";
    fd_ = ::mkstemp(path.data());
    if (fd_ < 0) return "cannot create a spill file in '" + dir + "': " + std::strerror(errno);
    ::unlink(path.c_str());  // gone with the process, however it ends
    max_chunks_ = std::max<std::size_t>(2, memory_bytes / chunk_);
    return {};
  }
  std::uint8_t* push(std::size_t len) {
    if (back_.empty() || back_.back().used + len > chunk_) {
      if (fd_ >= 0 && error_.empty() && !back_.empty() && front_.size() + back_.size() >= max_chunks_)
        spill_oldest_written();
      back_.push_back({fresh_chunk(), 0});
      bytes_ += chunk_;
    }
    Chunk& c = back_.back();
    std::uint8_t* p = c.data.get() + c.used;
    c.used += len;
    ++count_;
    return p;
  }
  bool empty() const { return count_ == 0; }
  std::size_t size() const { return count_; }
  /// The next record; it stays valid until the next pop().
  /// Records begin with a u32 whose low 12 bits are their total length.
  const std::uint8_t* pop() {
    if (front_.empty() || read_ >= front_.front().used) {
      if (!front_.empty()) {
        // The chunk just read out (the last record returned lives in it) becomes the spare.
        spare_ = std::move(front_.front().data);
        front_.pop_front();
        bytes_ -= chunk_;
      }
      read_ = 0;
      if (!disk_.empty()) {
        read_back_oldest_spilled();
      } else {
        front_.push_back(std::move(back_.front()));
        back_.pop_front();
      }
    }
    const std::uint8_t* p = front_.front().data.get() + read_;
    std::uint32_t head;
    std::memcpy(&head, p, 4);
    read_ += head & kLengthMask;
    --count_;
    return p;
  }
  /// In memory (the search's memory bound counts this).
  std::size_t memory_bytes() const { return bytes_ + (spare_ ? chunk_ : 0); }
  std::size_t spilled_bytes() const { return spilled_; }
  std::size_t peak_spilled_bytes() const { return peak_spilled_; }
  /// Why spilling stopped (a failed write: the queue then stays in memory), or empty.
  const std::string& spill_error() const { return error_; }

 private:
  static constexpr std::size_t kDefaultChunk = 4u << 20;
 public:
  static constexpr std::uint32_t kLengthBits = 12, kLengthMask = (1u << kLengthBits) - 1;
  /// The depth a frontier record can carry (20 bits); deeper states are reported at this depth.
  static constexpr std::uint32_t kMaxDepth = (1u << (32 - kLengthBits)) - 1;

 private:
  struct Chunk {
    std::unique_ptr<std::uint8_t[]> data;
    std::size_t used;
  };
  struct Spilled {
    off_t at;
    std::size_t used;
  };
  std::unique_ptr<std::uint8_t[]> fresh_chunk() {
    // A chunk already read is reused: a fresh one costs a page fault per 4 KB on first touch.
    if (spare_) return std::move(spare_);
    return std::unique_ptr<std::uint8_t[]>(new std::uint8_t[chunk_]);
  }
  void spill_oldest_written() {
    Chunk& c = back_.front();  // complete: only back_.back() is still written, and it is full
    std::size_t done = 0;
    while (done < c.used) {
      const ssize_t n = ::pwrite(fd_, c.data.get() + done, c.used - done, write_at_ + static_cast<off_t>(done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {  // (the disk is full, say): no more spilling; what is on disk stays readable
        error_ = std::string("writing the frontier spill file failed (") + std::strerror(n < 0 ? errno : ENOSPC) +
                 "); the rest of the frontier stays in memory";
        return;
      }
      done += static_cast<std::size_t>(n);
    }
    disk_.push_back({write_at_, c.used});
    write_at_ += static_cast<off_t>(c.used);
    spilled_ += c.used;
    peak_spilled_ = std::max(peak_spilled_, spilled_);
    spare_ = std::move(c.data);
    back_.pop_front();
    bytes_ -= chunk_;
  }
  void read_back_oldest_spilled() {
    const Spilled d = disk_.front();
    disk_.pop_front();
    Chunk c{fresh_chunk(), d.used};
    std::size_t done = 0;
    while (done < d.used) {
      const ssize_t n = ::pread(fd_, c.data.get() + done, d.used - done, d.at + static_cast<off_t>(done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw std::runtime_error(std::string("roleswap::model: reading the frontier spill file failed: ") +
                                           std::strerror(n < 0 ? errno : EIO));
      done += static_cast<std::size_t>(n);
    }
    spilled_ -= d.used;
    if (disk_.empty()) {
      // Caught up: start the file over (frees its blocks).
      if (::ftruncate(fd_, 0) == 0) write_at_ = 0;
    } else {
      (void)::fallocate(fd_, FALLOC_FL_PUNCH_HOLE | FALLOC_FL_KEEP_SIZE, d.at, static_cast<off_t>(d.used));
    }
    front_.push_back(std::move(c));
    bytes_ += chunk_;
  }
  std::deque<Chunk> front_, back_;
  std::deque<Spilled> disk_;
  std::unique_ptr<std::uint8_t[]> spare_;  ///< one chunk kept for reuse
  std::size_t read_ = 0;
  std::size_t count_ = 0;
  std::size_t bytes_ = 0;
  std::size_t chunk_;
  int fd_ = -1;
  std::size_t max_chunks_ = 0;
  off_t write_at_ = 0;
  std::size_t spilled_ = 0, peak_spilled_ = 0;
  std::string error_;
};

struct [[gnu::packed]] Parent {
  std::uint32_t parent;
  std::uint16_t action;
};
static_assert(sizeof(Parent) == 6);

struct Edge {
  std::uint32_t src, dst, label;
  std::uint16_t action;
};

inline std::uint64_t fingerprint(const std::uint8_t* bytes, std::size_t len) { return XXH3_64bits(bytes, len); }

}  // namespace detail

template <class NodeT = Node>
class Checker {
 public:
  Checker(const Cluster<NodeT>& cluster, SearchOptions opt) : c_(cluster), opt_(opt) {}

  SearchResult run() {
    start_ = std::chrono::steady_clock::now();
    cpu_start_ = detail::cpu_now();
    init_outcomes();
    compact_ = opt_.compact && !opt_.exact && opt_.search != SearchKind::random;
    use_cache_ = opt_.step_cache && c_.caches_steps();
    // Only breadth-first search expands states in parallel (depth-first and random order depend on
    // each step's outcome at once).
    const std::size_t workers = opt_.search == SearchKind::bfs ? std::max<std::size_t>(1, opt_.workers) : 1;
    scratch_.clear();
    for (std::size_t k = 0; k < workers; ++k) scratch_.push_back(std::make_unique<Scratch>());
    const bool graph = opt_.liveness && !compact_ && opt_.search != SearchKind::random && !c_.spec().symmetry &&
                       !c_.spec().collect_inert;
    if (opt_.search == SearchKind::random) {
      random_walks();
    } else {
      const auto mode = opt_.exact ? detail::Visited::Mode::exact
                        : graph    ? detail::Visited::Mode::fingerprint_ids
                                   : detail::Visited::Mode::fingerprints;
      keep_parents_ = !compact_;
      explore(mode, graph);
      if (compact_) rebuild_traces();
    }
    finish(graph);
    return std::move(res_);
  }

  /// Replays a path; returns the worlds after each step (index 0 = initial) and the effects.
  struct Replayed {
    std::vector<World> worlds;
    std::vector<Action> actions;
    std::vector<StepEffects> effects;
  };
  static Replayed replay(const Cluster<NodeT>& c, const Path& path) {
    Replayed r;
    World w = c.initial();
    r.worlds.push_back(w);
    for (std::uint16_t k : path.steps) {
      std::optional<Action> chosen;
      std::uint16_t n = 0;
      c.for_each_action(w, [&](const Action& a) {
        if (n++ == k) chosen = a;
      });
      if (!chosen) throw std::runtime_error("replay: step index out of range");
      auto take = [&](const Action& a) {
        StepEffects eff;
        World next;
        next.assign(w);
        if (c.apply_keeping_inert(next, a, eff) != StepStatus::ok) throw std::runtime_error("replay: step blocked");
        r.actions.push_back(a);
        r.effects.push_back(eff);
        r.worlds.push_back(next);
        w.assign(next);
      };
      take(*chosen);
      // The search removed the inert messages with the step (ClusterSpec::collect_inert); the trace
      // delivers them, so that it is a run of the unreduced model (which replay files are).
      for (int i; (i = c.first_inert(w)) >= 0;)
        take(Action{ActionKind::deliver, w.net[static_cast<std::size_t>(i)].msg.to, static_cast<std::uint16_t>(i)});
    }
    return r;
  }

 private:
  // What expanding one state needs for itself: the step's scratch, the caches, and the expanded
  // state's hashes, values and facts. One per search thread, so that nothing a step writes is shared.
  struct Scratch {
    World w, next;
    StepEffects eff;
    typename Cluster<NodeT>::RecordHashes hashes;   ///< of the state being expanded
    typename Cluster<NodeT>::StepCache cache;        ///< the cache of local steps
    typename Cluster<NodeT>::ParentValues values;    ///< what cached steps need of the expanded state
    TeamFacts facts;
    bool exclusive = true;                           ///< S1 on the state being expanded
    typename Cluster<NodeT>::DecodeCache decoded;    ///< decoded node and message records
    std::vector<std::uint8_t> buf;                   ///< --check-determinism's re-executed records
  };
  /// States taken off the BFS frontier at once (a round: expanded, then looked up in order), per
  /// worker when there are several. One thread gains most from short rounds (the round's successors
  /// stay in the cache); workers need long ones to share the work (roleswap-check runs of the large
  /// configuration, docs/verification.md).
  static constexpr std::size_t kRoundSequential = 8, kRoundPerWorker = 128;

  // ---- bookkeeping --------------------------------------------------------------------------------

  void init_outcomes() {
    for (Property p : {Property::S1, Property::S2, Property::S3, Property::deadlock, Property::L1, Property::L2,
                       Property::sometimes_commit, Property::sometimes_roles_move}) {
      PropertyOutcome o;
      o.property = p;
      res_.properties.push_back(o);
    }
    if (opt_.check_determinism) {
      PropertyOutcome o;
      o.property = Property::determinism;
      res_.properties.push_back(o);
    }
    const TeamConfig& cfg = c_.team();
    for (RoleId role = 0; role < cfg.roles; ++role)
      if (cfg.pinned_robot[role] == kNoRobot) roles_to_move_ |= 1u << role;
    for (RobotId r = 0; r < cfg.robots; ++r)
      if (cfg.initial[r] != kNoRole) initial_holder_[cfg.initial[r]] = r;
    initial_roles_.fill(0);
    for (RoleId role = 0; role < 32; ++role)
      if (initial_holder_[role] < kMaxRobots) initial_roles_[initial_holder_[role]] |= 1u << role;
  }
  PropertyOutcome& outcome(Property p) {
    for (auto& o : res_.properties)
      if (o.property == p) return o;
    return res_.properties.front();
  }
  bool violated(Property p) { return outcome(p).verdict == Verdict::violated; }

  Path path_to(std::uint32_t id) const {
    Path p;
    if (!keep_parents_) return p;  // compaction: rebuilt afterwards (rebuild_traces)
    while (id != 0) {
      p.steps.push_back(parents_[id].action);
      id = parents_[id].parent;
    }
    std::reverse(p.steps.begin(), p.steps.end());
    return p;
  }
  void report(Property p, Path path, std::string note = {}) {
    PropertyOutcome& o = outcome(p);
    if (o.verdict == Verdict::violated) return;
    o.verdict = Verdict::violated;
    o.witness = std::move(path);
    o.note = std::move(note);
  }
  // Walks (random search) keep their path explicitly; explore() uses the parent log.
  Path current_path(std::uint32_t parent_id, std::uint16_t action) const {
    Path p = walk_ ? *walk_ : path_to(parent_id);
    p.steps.push_back(action);
    return p;
  }

  // ---- per-transition checks (shared by every search) -----------------------------------------------

  // Checks a transition parent --action--> w (already applied). Returns nothing; records violations.
  void check_transition(const World& w, const StepEffects& eff, std::uint32_t parent_id, std::uint16_t action,
                        bool new_state) {
    if (eff.stale_acted && !violated(Property::S3)) report(Property::S3, current_path(parent_id, action),
                                                           "a stale message changed its receiver's state");
    for (const Event& e : eff.out.events) {
      if (e.kind == EventKind::swap_committed && !commit_seen_) {
        commit_seen_ = true;
        commit_path_ = current_path(parent_id, action);
      }
      if (e.kind == EventKind::role_taken && e.role < 32 && initial_holder_[e.role] != eff.actor)
        roles_moved_ |= 1u << e.role;
    }
    if (!new_state) return;
    if (!violated(Property::S1) && !exclusive_roles(c_.team(), w))
      report(Property::S1, current_path(parent_id, action), "a role is held by two robots (or a pin is broken)");
    if (!violated(Property::S2) && !valid_when_quiet(c_, w))
      report(Property::S2, current_path(parent_id, action), "the team is quiet and the roles held are not a valid assignment");
  }

  // Expands one state: calls sink(action index, action, successor, effects) for every unblocked
  // successor. Also decides deadlock for the state.
  template <class Sink>
  void expand(const World& w, std::uint32_t id, Sink&& sink) {
    std::uint16_t k = 0;
    std::size_t protocol_steps = 0, blocked_protocol = 0;
    Scratch& s = *scratch_[0];
    c_.for_each_action(w, [&](const Action& a) {
      const std::uint16_t index = k++;
      s.next.assign(w);
      const StepStatus st = c_.apply(s.next, a, s.eff);
      if (st == StepStatus::blocked) {
        ++res_.blocked;
        if (a.is_protocol_step()) ++blocked_protocol;
        return;
      }
      if (a.is_protocol_step()) ++protocol_steps;
      if (opt_.check_determinism) check_determinism(s, w, a, id, index);
      sink(index, a, s.next, s.eff);
    });
    if (protocol_steps == 0 && busy_mask(w) != 0 && !violated(Property::deadlock)) {
      Path p = walk_ ? *walk_ : path_to(id);
      report(Property::deadlock, std::move(p),
             blocked_protocol ? "every protocol step waits on a full link (raise --channel-capacity)"
                              : "a robot is busy and no delivery or timer can happen");
    }
  }

  void check_determinism(Scratch& s, const World& w, const Action& a, std::uint32_t id, std::uint16_t index) {
    World again;
    again.assign(w);
    StepEffects eff2;
    c_.apply(again, a, eff2);
    std::size_t l1 = c_.encode(s.next, buf_.data());
    std::size_t l2 = c_.encode(again, s.buf.data());
    if (l1 != l2 || std::memcmp(buf_.data(), s.buf.data(), l1) != 0 || eff2.out.messages.size() != s.eff.out.messages.size())
      report_nondeterministic(id, index);
  }
  void report_nondeterministic(std::uint32_t parent_id, std::uint16_t index) {
    report(Property::determinism, current_path(parent_id, index), "re-executing the step gave another successor");
  }

  std::uint32_t label_of(const World& parent, const Action& a) const {
    if (a.kind == ActionKind::timer) return 0x100u + a.robot;
    if (a.kind == ActionKind::advance) return 0x200u;
    std::uint8_t rec[64];
    const std::size_t len = c_.message_record(parent.net[a.arg], rec, false);
    return static_cast<std::uint32_t>(XXH3_64bits(rec, len)) | 0x80000000u;
  }

  // ---- exhaustive search ----------------------------------------------------------------------------

  // One successor of the state being expanded, kept until the whole batch is looked up (so that the
  // fingerprint table's cache misses overlap: every slot is prefetched before the first insert).
  struct Successor {
    Action action;
    std::uint16_t index;
    std::uint16_t busy;
    std::uint32_t off, len;  ///< built: the record in the arena; else its length (the delta is in the batch)
    std::uint64_t fp;
    bool built;              ///< the record exists (the full path); else only its delta
    std::uint32_t roles_moved;
    std::uint32_t label;  ///< graph: the fairness label of a protocol step
    bool stale_acted, commit, exclusive, valid_quiet;
    bool cached;             ///< served by the cache of local steps
    bool nondeterministic;   ///< --check-determinism: re-executing the step gave another successor
    std::uint8_t emitted;  ///< messages the step sent (--check-determinism compares them)
  };

  // What check_successor() needs of the step just taken from w (s.next, s.eff).
  void summarise(const Scratch& s, Successor& sc, const World& w, bool graph) const {
    sc.stale_acted = s.eff.stale_acted;
    for (const Event& e : s.eff.out.events) {
      if (e.kind == EventKind::swap_committed) sc.commit = true;
      if (e.kind == EventKind::role_taken && e.role < 32 && initial_holder_[e.role] != s.eff.actor)
        sc.roles_moved |= 1u << e.role;
    }
    sc.exclusive = exclusive_roles(c_.team(), s.next);
    sc.valid_quiet = valid_when_quiet(c_, s.next);
    sc.busy = graph ? liveness_mask(s.next) : 0;
    sc.label = graph && sc.action.is_protocol_step() ? label_of(w, sc.action) : 0;
    sc.emitted = static_cast<std::uint8_t>(s.eff.out.messages.size());
  }

  // What check_successor() needs of a step the cache served: the parent's facts with the stepping
  // robot's replaced (`e`; null for a drop or duplication, where no robot changed).
  void summarise_cached(const Scratch& s, Successor& sc, const World& w, const typename Cluster<NodeT>::LocalStep* e,
                        std::uint8_t nmsg, bool graph) const {
    const RobotId r = sc.action.robot;
    TeamFacts t = s.facts;
    if (e) t.set(r, facts_of(e->after));
    t.nmsg = nmsg;
    sc.stale_acted = e && e->stale_acted;
    sc.commit = e && e->commit;
    sc.roles_moved = e ? e->roles_taken & ~initial_roles_[r] : 0;
    // Roles as the parent's: so is S1's verdict.
    sc.exclusive = !e || t.holdings[r] == s.facts.holdings[r] ? s.exclusive : exclusive_roles(c_.team(), t);
    sc.valid_quiet = valid_when_quiet(c_.team(), t);
    sc.busy = graph ? liveness_mask(t) : 0;
    sc.label = graph && sc.action.is_protocol_step() ? label_of(w, sc.action) : 0;
    sc.emitted = e ? e->nfresh : 0;
  }

  // Before expanding w: what cached steps need of it (see Cluster::apply_cached).
  void prepare_expansion(Scratch& s, const World& w, bool values_known = false) const {
    if (!use_cache_) return;
    if (!values_known) c_.parent_values(w, s.values);
    s.facts = facts_of(w);
    s.exclusive = exclusive_roles(c_.team(), s.facts);
  }

  // One successor of w (record prec, hashes h): from the cache of local steps where it can serve the
  // step, else the full path (apply_fingerprinted). Fills the fingerprint, the record (`built`) or the
  // delta, and the summary.
  [[gnu::always_inline]] StepStatus successor(Scratch& s, const World& w, const std::uint8_t* prec, const typename Cluster<NodeT>::RecordHashes& h,
                       typename Cluster<NodeT>::Delta& d, std::uint8_t* out, std::size_t& len, bool& built,
                       std::uint64_t& fp, Successor& sc, bool graph) const {
    const Action& a = sc.action;
    if (use_cache_) {
      const typename Cluster<NodeT>::LocalStep* e = nullptr;
      switch (c_.apply_cached(w, prec, h, s.values, a, s.cache, d, len, fp, e)) {
        case Cluster<NodeT>::Cached::blocked: return StepStatus::blocked;
        case Cluster<NodeT>::Cached::ok:
          built = false;
          sc.cached = true;
          summarise_cached(s, sc, w, e, d.nmsg, graph);
          return StepStatus::ok;
        case Cluster<NodeT>::Cached::full_path: break;
      }
    }
    s.next.assign(w);
    if (c_.apply_fingerprinted(w, h, s.next, a, s.eff, d, out, len, built, fp) == StepStatus::blocked)
      return StepStatus::blocked;
    summarise(s, sc, w, graph);
    return StepStatus::ok;
  }

  bool safety_violated() {
    for (Property p : {Property::S1, Property::S2, Property::S3, Property::deadlock, Property::determinism})
      if (violated(p)) return true;
    return false;
  }

  // The checks of check_transition(), from a successor's summary.
  void check_successor(const Successor& sc, std::uint32_t parent_id, bool new_state) {
    if (sc.stale_acted && !violated(Property::S3))
      report(Property::S3, current_path(parent_id, sc.index), "a stale message changed its receiver's state");
    if (sc.commit && !commit_seen_) {
      commit_seen_ = true;
      commit_path_ = current_path(parent_id, sc.index);
    }
    roles_moved_ |= sc.roles_moved;
    if (!new_state) return;
    if (!sc.exclusive && !violated(Property::S1))
      report(Property::S1, current_path(parent_id, sc.index), "a role is held by two robots (or a pin is broken)");
    if (!sc.valid_quiet && !violated(Property::S2))
      report(Property::S2, current_path(parent_id, sc.index), "the team is quiet and the roles held are not a valid assignment");
  }

  // --check-determinism on the fast path: the step again gives the same record, and the reference path
  // (apply + encode) gives it too (which also checks the explorer's incremental encoding). Reports
  // nothing (it may run on a worker thread): the caller reports a false.
  bool deterministic_fast(Scratch& s, const World& w, const std::uint8_t* prec, const Action& a,
                          const std::uint8_t* rec, std::size_t len, std::uint64_t fp, std::size_t emitted) const {
    World again;
    again.assign(w);
    StepEffects eff2;
    std::size_t len2 = 0;
    c_.apply_encoded(w, prec, again, a, eff2, s.buf.data(), len2);
    bool same = len2 == len && std::memcmp(s.buf.data(), rec, len) == 0 && eff2.out.messages.size() == emitted;
    World ref;
    ref.assign(w);
    StepEffects eff3;
    c_.apply(ref, a, eff3);
    const std::size_t len3 = c_.encode(ref, s.buf.data());
    same = same && len3 == len && std::memcmp(s.buf.data(), rec, len) == 0;
    same = same && c_.fingerprint(s.buf.data()) == fp;  // the incremental fingerprint is the record's
    return same;
  }

  // The successors of one expanded state, fingerprinted (their table slots prefetched) before any is
  // looked up.
  struct Batch {
    std::uint32_t id = 0;
    std::uint32_t depth = 0;
    bool deadlock = false, blocked_protocol = false;
    std::uint64_t blocked = 0;  ///< steps that waited on a full link (counted when the batch is looked up)
    std::vector<Successor> succs;
    std::vector<std::uint8_t> arena;  ///< records of the successors built on the full path
    std::size_t used = 0;
    std::vector<typename Cluster<NodeT>::Delta> deltas;  ///< the others' deltas from the parent's record
    std::vector<std::uint8_t> prec;                      ///< the parent's record
  };

  void explore(detail::Visited::Mode mode, bool graph) {
    detail::Visited visited(mode);
    const std::size_t maxlen = c_.max_encoded_size();
    buf_.resize(maxlen + 16);
    for (auto& sp : scratch_) sp->buf.resize(maxlen + 16);
    const bool lifo = opt_.search == SearchKind::dfs;
    const bool exact = mode == detail::Visited::Mode::exact;
    // BFS frontier records: [u32: total length (12 bits) | depth (20 bits)][u32 id][encoding], in one
    // FIFO. A depth beyond kMaxDepth (only time-passing loops get near it) stays at kMaxDepth and the
    // result says so.
    using Q = detail::RecordQueue;
    constexpr std::size_t kHead = 8;
    if (c_.max_encoded_size() + kHead > Q::kLengthMask) throw std::logic_error("roleswap::model: a state record is too long for the frontier");
    detail::RecordQueue queue(opt_.frontier_chunk_bytes);
    if (!lifo && !opt_.spill_dir.empty()) {
      const std::string err = queue.spill_to(opt_.spill_dir, opt_.frontier_memory_bytes);
      if (!err.empty()) throw std::runtime_error("roleswap::model: " + err);
    }
    // Makes room for a record of `len` bytes and returns where to write it.
    auto push_slot = [&](std::uint32_t id, std::uint32_t depth, std::size_t len) {
      const auto total = static_cast<std::uint32_t>(kHead + len);
      const std::uint32_t head = total | std::min(depth, Q::kMaxDepth) << Q::kLengthBits;
      std::uint8_t* p = queue.push(total);
      std::memcpy(p, &head, 4);
      std::memcpy(p + 4, &id, 4);
      return p + kHead;
    };
    auto push = [&](std::uint32_t id, std::uint32_t depth, const std::uint8_t* b, std::size_t len) {
      std::memcpy(push_slot(id, depth, len), b, len);
    };

    World w0 = c_.initial();
    const std::size_t len0 = c_.encode(w0, buf_.data());
    visited.insert(buf_.data(), len0, c_.fingerprint(buf_.data()), 0);
    std::uint64_t states = 1;
    if (keep_parents_) parents_.push_back({0, 0});
    if (graph) busy_.push_back(liveness_mask(w0));
    if (!lifo) res_.layers.assign(1, 1);
    // DFS: a stack of the states on the current path, each with its record and the index of the next
    // step to try. A state's successors are computed one at a time and the first new one is entered,
    // so memory is the path (its depth times a record), not every unexplored successor. A frame's
    // depth is its index on the path.
    struct Frame {
      std::uint32_t id;
      std::uint16_t cursor;
      std::uint32_t protocol_steps, blocked_protocol;
      std::size_t at;  ///< where its record starts in path_bytes
    };
    std::vector<Frame> path;
    std::vector<std::uint8_t> path_bytes;
    if (lifo) {
      path.push_back({0, 0, 0, 0, 0});
      path_bytes.assign(buf_.data(), buf_.data() + len0);
    } else {
      push(0, 0, buf_.data(), len0);
    }
    if (!exclusive_roles(c_.team(), w0)) report(Property::S1, Path{});
    if (!valid_when_quiet(c_, w0)) report(Property::S2, Path{});

    std::uint64_t lookups = 0;
    auto last_progress = start_;
    bool stopped = false;

    const std::size_t workers = scratch_.size();
    const bool parallel = workers > 1;
    // Every successor of the state in bt.prec: decode, step, fingerprint (sequential: prefetch its
    // slot). Writes only `s` and `bt`, so that workers run it while the main thread looks batches up.
    auto build = [&](Scratch& s, Batch& bt) {
      bt.succs.clear();
      bt.used = 0;
      bt.blocked = 0;
      const std::uint8_t* prec = bt.prec.data();
      World& w = s.w;
      c_.expand_record(prec, w, s.decoded, s.hashes, use_cache_ ? &s.values : nullptr);
      prepare_expansion(s, w, true);
      std::uint16_t k = 0;
      std::size_t protocol_steps = 0, blocked_protocol = 0;
      c_.for_each_action(w, [&](const Action& a) {
        const std::uint16_t index = k++;
        if (bt.arena.size() < bt.used + maxlen) bt.arena.resize(2 * bt.arena.size() + maxlen);
        if (bt.deltas.size() <= bt.succs.size()) bt.deltas.resize(2 * bt.deltas.size() + 16);
        std::size_t len = 0;
        bool built = false;
        std::uint64_t fp = 0;
        std::uint8_t* out = bt.arena.data() + bt.used;
        auto& delta = bt.deltas[bt.succs.size()];
        Successor sc{};
        sc.action = a;
        sc.index = index;
        if (successor(s, w, prec, s.hashes, delta, out, len, built, fp, sc, graph) == StepStatus::blocked) {
          ++bt.blocked;
          if (a.is_protocol_step()) ++blocked_protocol;
          return;
        }
        if (a.is_protocol_step()) ++protocol_steps;
        sc.off = static_cast<std::uint32_t>(bt.used);
        sc.len = static_cast<std::uint32_t>(len);
        sc.built = built;
        sc.fp = fp;
        if (!parallel) visited.prefetch(sc.fp);  // (parallel: the table may be growing meanwhile; flush prefetches)
        if (opt_.check_determinism) {
          if (!built) c_.assemble(prec, delta, out);
          sc.nondeterministic = !deterministic_fast(s, w, prec, a, out, len, fp, sc.emitted);
        }
        if (built) bt.used += len;
        bt.succs.push_back(sc);
      });
      bt.deadlock = protocol_steps == 0 && busy_mask(w) != 0;
      bt.blocked_protocol = blocked_protocol != 0;
    };

    // Every few thousand states: the frontier's peak, the progress line, the memory bound.
    auto sample = [&](std::size_t fbytes, std::size_t fstates, std::uint32_t depth) {
      const auto now = std::chrono::steady_clock::now();
      if (fbytes > res_.peak_frontier) res_.peak_frontier = fbytes;
      if (opt_.progress && now - last_progress >= std::chrono::seconds(1)) {
        last_progress = now;
        const double el = std::chrono::duration<double>(now - start_).count();
        char disk[48] = "";
        if (queue.spilled_bytes())
          std::snprintf(disk, sizeof disk, " + %.1f MB on disk", static_cast<double>(queue.spilled_bytes()) / 1e6);
        std::fprintf(stderr, "states %llu  rate %.0f/s  frontier %zu states (%.1f MB%s)  depth %u  elapsed %.0fs\n",
                     static_cast<unsigned long long>(states), static_cast<double>(states) / el, fstates,
                     static_cast<double>(fbytes) / 1e6, disk, depth, el);
      }
      if (opt_.max_memory_bytes && visited.memory_bytes() + fbytes + search_memory_bytes(graph) > opt_.max_memory_bytes) {
        res_.stop_reason = "memory bound reached";
        stopped = true;
      }
    };
    // After each expansion: the state bound, --stop-at-first, the properties asked to stop at.
    auto check_bounds = [&] {
      if (opt_.max_states && states >= opt_.max_states) {
        res_.stop_reason = "state bound reached";
        stopped = true;
      }
      if (opt_.stop_at_first && safety_violated()) {
        res_.stop_reason = "stopped at the first violation (--stop-at-first)";
        stopped = true;
      }
      if (!stop_when_.empty()) {
        bool all = true;
        for (Property p : stop_when_) all = all && violated(p);
        if (all) stopped = true;
      }
    };

    // Looks a batch up, in order (so that "first" and "shortest" mean what they meant), then decides
    // whether to stop.
    std::uint32_t flushed_depth = 0;  // of the last batch looked up
    bool depth_bound_met = false;     // a state at --max-depth was found
    auto flush = [&](Batch& bt) {
      flushed_depth = bt.depth;
      if (res_.layers.size() < std::size_t{bt.depth} + 2) res_.layers.resize(std::size_t{bt.depth} + 2, 0);
      if (bt.depth > res_.depth) res_.depth = bt.depth;
      if (bt.depth >= Q::kMaxDepth) res_.depth_saturated = true;
      res_.blocked += bt.blocked;
      if (bt.deadlock && !violated(Property::deadlock))
        report(Property::deadlock, path_to(bt.id),
               bt.blocked_protocol ? "every protocol step waits on a full link (raise --channel-capacity)"
                                   : "a robot is busy and no delivery or timer can happen");
      const std::uint8_t* prec = bt.prec.data();
      for (std::size_t i = 0; i < bt.succs.size(); ++i) {
        const Successor& sc = bt.succs[i];
        if (sc.nondeterministic)
          report_nondeterministic(bt.id, sc.index);
        ++res_.transitions;
        ++lookups;
        if (sc.cached) ++res_.cached_steps;
        const std::uint8_t* b = bt.arena.data() + sc.off;
        if (!sc.built && exact) {  // exact mode stores whole records: build it now
          c_.assemble(prec, bt.deltas[i], buf_.data());
          b = buf_.data();
        }
        const auto [sid, inserted] = visited.insert(b, sc.len, sc.fp, static_cast<std::uint32_t>(states));
        if (inserted) {
          ++states;
          ++res_.layers[bt.depth + 1];
          if (keep_parents_) parents_.push_back({bt.id, sc.index});
          if (graph) busy_.push_back(sc.busy);
          if (opt_.max_depth && bt.depth + 1 >= opt_.max_depth) {
            depth_bound_met = true;  // checked (below), never expanded: not queued
          } else {
            std::uint8_t* slot = push_slot(sid, bt.depth + 1, sc.len);
            if (sc.built || exact) std::memcpy(slot, b, sc.len);
            else c_.assemble(prec, bt.deltas[i], slot);
          }
        }
        if (graph && sc.action.is_protocol_step()) edges_.push_back({bt.id, sid, sc.label, sc.index});
        check_successor(sc, bt.id, inserted);
      }

      if ((states & 0xFFF) == 0 || (res_.transitions & 0x3FFF) < bt.succs.size())
        sample(queue.memory_bytes(), queue.size(), bt.depth);
      check_bounds();
    };
    std::vector<std::uint8_t> child(lifo ? maxlen + 16 : 0);
    typename Cluster<NodeT>::Delta delta;
    // The decoded state and its component hashes, kept per level of the path (the first
    // kDecodedLevels), so that returning to a state does not decode it again; deeper levels share one.
    struct Decoded {
      World w;
      typename Cluster<NodeT>::RecordHashes h;
      std::uint32_t id = UINT32_MAX;
    };
    constexpr std::size_t kDecodedLevels = 1024;
    std::vector<std::unique_ptr<Decoded>> levels;
    Decoded deep;
    while (lifo && !stopped && !path.empty()) {
      Frame& f = path.back();
      const std::uint8_t* prec = path_bytes.data() + f.at;
      const std::size_t level = path.size() - 1;
      if (level < kDecodedLevels && levels.size() <= level) levels.push_back(std::make_unique<Decoded>());
      Decoded& dc = level < kDecodedLevels ? *levels[level] : deep;
      Scratch& s = *scratch_[0];
      if (dc.id != f.id) {
        c_.expand_record(prec, dc.w, s.decoded, dc.h, nullptr);
        dc.id = f.id;
      }
      const World& here = dc.w;
      prepare_expansion(s, here);
      if (level > res_.depth) res_.depth = level;
      bool entered = false;
      std::uint32_t child_id = 0;
      std::size_t child_len = 0;
      std::uint16_t k = 0;
      c_.for_each_action(here, [&](const Action& a) {
        const std::uint16_t index = k++;
        if (entered || index < f.cursor) return;
        f.cursor = static_cast<std::uint16_t>(index + 1);
        std::size_t len = 0;
        bool built = false;
        std::uint64_t fp = 0;
        Successor sc{};
        sc.action = a;
        sc.index = index;
        if (successor(s, here, prec, dc.h, delta, child.data(), len, built, fp, sc, graph) == StepStatus::blocked) {
          ++res_.blocked;
          if (a.is_protocol_step()) ++f.blocked_protocol;
          return;
        }
        if (a.is_protocol_step()) ++f.protocol_steps;
        if (!built && (exact || opt_.check_determinism)) {
          c_.assemble(prec, delta, child.data());
          built = true;
        }
        if (opt_.check_determinism && !deterministic_fast(s, here, prec, a, child.data(), len, fp, sc.emitted))
          report_nondeterministic(f.id, index);
        ++res_.transitions;
        ++lookups;
        if (sc.cached) ++res_.cached_steps;
        const auto [sid, inserted] = visited.insert(child.data(), len, fp, static_cast<std::uint32_t>(states));
        if (inserted) {
          ++states;
          if (keep_parents_) parents_.push_back({f.id, index});
          if (graph) busy_.push_back(sc.busy);
          if (!built) c_.assemble(prec, delta, child.data());
          entered = true;
          child_id = sid;
          child_len = len;
        }
        if (graph && a.is_protocol_step()) edges_.push_back({f.id, sid, sc.label, index});
        check_successor(sc, f.id, inserted);
      });
      if (entered) {
        path.push_back({child_id, 0, 0, 0, path_bytes.size()});
        path_bytes.insert(path_bytes.end(), child.data(), child.data() + child_len);
        if ((states & 0xFFF) == 0)
          sample(path_bytes.capacity() + path.capacity() * sizeof(Frame) + levels.size() * sizeof(Decoded), path.size(),
                 static_cast<std::uint32_t>(path.size() - 1));
      } else {
        if (f.protocol_steps == 0 && busy_mask(here) != 0 && !violated(Property::deadlock))
          report(Property::deadlock, path_to(f.id),
                 f.blocked_protocol ? "every protocol step waits on a full link (raise --channel-capacity)"
                                    : "a robot is busy and no delivery or timer can happen");
        path_bytes.resize(f.at);
        path.pop_back();
      }
      check_bounds();
    }
    // BFS in rounds of states taken off the queue at once (kRoundSequential, or kRoundPerWorker per
    // worker). With several workers, the next round is expanded (in parallel) while the main thread
    // looks the current one's batches up and queues their new states. Batches are looked up strictly
    // in the order their states left the queue, so the states found, their order, every count and
    // every "first" and "shortest" are the sequential search's whatever the number of workers.
    std::vector<Batch> rounds[2];
    const std::size_t round_size = parallel ? kRoundPerWorker * workers : kRoundSequential;
    rounds[0].resize(round_size);
    rounds[1].resize(round_size);
    auto take = [&](std::vector<Batch>& r) {
      const std::size_t n = std::min(queue.size(), r.size());
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint8_t* rec = queue.pop();
        std::uint32_t head;
        std::memcpy(&head, rec, 4);
        const std::uint32_t total = head & Q::kLengthMask;
        r[i].depth = head >> Q::kLengthBits;
        std::memcpy(&r[i].id, rec + 4, 4);
        r[i].prec.assign(rec + kHead, rec + total);  // kept: new successors' records are built from it
      }
      return n;
    };
    // The hand-offs between the main thread and the workers (a round's records out, its batches back)
    // are made visible again with atomics of our own: TBB's are inside libtbb, which ThreadSanitizer
    // does not see, so that a TSan build checks everything else. One pair per chunk of 4 states.
    std::atomic<std::uint64_t> handoff{0};
    auto build_all = [&](std::vector<Batch>& r, std::size_t n) {  // after a release of `handoff` by the main thread
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4), [&](const tbb::blocked_range<std::size_t>& range) {
        (void)handoff.load(std::memory_order_acquire);
        Scratch& s = *scratch_[static_cast<std::size_t>(tbb::this_task_arena::current_thread_index())];
        for (std::size_t i = range.begin(); i != range.end(); ++i) build(s, r[i]);
        handoff.fetch_add(1, std::memory_order_acq_rel);
      });
    };
    std::optional<tbb::global_control> threads;  // TBB's default allows one thread per core
    std::optional<tbb::task_arena> arena;
    tbb::task_group expanding;
    if (parallel) {
      threads.emplace(tbb::global_control::max_allowed_parallelism, workers);
      arena.emplace(static_cast<int>(workers));
    }
    std::size_t cur = 0, ncur = 0;
    while (!lifo && !stopped) {
      if (ncur == 0) {
        ncur = take(rounds[cur]);
        if (ncur == 0) break;
        if (parallel) {
          handoff.fetch_add(1, std::memory_order_release);
          arena->execute([&] { build_all(rounds[cur], ncur); });
          (void)handoff.load(std::memory_order_acquire);
        }
        else
          for (std::size_t i = 0; i < ncur; ++i) build(*scratch_[0], rounds[cur][i]);
      }
      std::vector<Batch>& now = rounds[cur];
      std::vector<Batch>& ahead = rounds[1 - cur];
      const std::size_t nahead = parallel ? take(ahead) : 0;  // already queued: they follow `now` in order
      if (nahead) {
        handoff.fetch_add(1, std::memory_order_release);
        arena->execute([&] { expanding.run([&] { build_all(ahead, nahead); }); });
      }
      for (std::size_t i = 0; i < ncur && !stopped; ++i) {
        // The next batch's slots again, while this one is looked up: workers did not prefetch them (see
        // build), and the rest of the round's work may have evicted what one thread prefetched.
        if (i + 1 < ncur)
          for (const Successor& sc : now[i + 1].succs) visited.prefetch(sc.fp);
        flush(now[i]);
      }
      if (nahead) {
        arena->execute([&] { expanding.wait(); });  // also when stopped: it uses `ahead`
        (void)handoff.load(std::memory_order_acquire);
      }
      cur = 1 - cur;
      ncur = nahead;
    }
    const bool depth_stop = depth_bound_met && !stopped;
    if (depth_stop) {
      res_.stop_reason = "depth bound reached";
      stopped = true;
    }
    res_.complete = !stopped;
    res_.states = states;
    res_.peak_spilled_bytes = queue.peak_spilled_bytes();
    res_.spill_error = queue.spill_error();
    if (!lifo) {
      // A stop after looking up a batch at depth d: every state at depth d or less had been queued
      // before the first of depth d was taken, and every shallower one expanded.
      res_.checked_depth = res_.complete ? static_cast<std::int64_t>(res_.depth)
                           : depth_stop    ? static_cast<std::int64_t>(opt_.max_depth)
                                           : static_cast<std::int64_t>(flushed_depth);
      while (res_.layers.size() > 1 && res_.layers.back() == 0) res_.layers.pop_back();
    }
    for (const auto& sp : scratch_) res_.step_cache_misses += sp->cache.misses;
    res_.visited_bytes = static_cast<double>(visited.memory_bytes());
    if (mode != detail::Visited::Mode::exact) {
      // TLC's estimate: each lookup that found a "visited" state could have met a different state with
      // the same fingerprint with probability states / 2^64.
      res_.collision_probability = std::min(1.0, static_cast<double>(lookups) * static_cast<double>(res_.states) / 0x1p64);
    }
  }

  // Compaction mode: a second search, with the parent log, rebuilds the traces of the violations the
  // first one found. The search order is deterministic, so it meets the same first violations; it stops
  // once it has them all.
  void rebuild_traces() {
    std::vector<Property> wanted;
    for (const auto& o : res_.properties)
      if (o.verdict == Verdict::violated && o.property != Property::sometimes_commit &&
          o.property != Property::sometimes_roles_move)
        wanted.push_back(o.property);
    if (wanted.empty()) return;
    const auto t0 = std::chrono::steady_clock::now();
    SearchResult first = std::move(res_);
    const bool first_commit = commit_seen_;
    const std::uint32_t first_moved = roles_moved_;
    res_ = SearchResult{};
    init_outcomes();
    commit_seen_ = false;
    roles_moved_ = 0;
    keep_parents_ = true;
    stop_when_ = wanted;
    explore(detail::Visited::Mode::fingerprints, false);
    for (Property p : wanted) {
      const PropertyOutcome* again = res_.find(p);
      for (auto& o : first.properties)
        if (o.property == p && again && again->witness) o.witness = again->witness;
    }
    first.trace_rebuild_states = res_.states;
    first.trace_rebuild_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    res_ = std::move(first);
    if (!commit_seen_) commit_path_ = Path{};
    commit_seen_ = first_commit;
    roles_moved_ = first_moved;
    stop_when_.clear();
    std::vector<detail::Parent>().swap(parents_);
  }

  // ---- random walks -------------------------------------------------------------------------------------

  void random_walks() {
    SplitMix64 rng(opt_.seed);
    absl::flat_hash_set<std::uint64_t> seen;
    buf_.resize(c_.max_encoded_size() + 16);
    scratch_[0]->buf.resize(c_.max_encoded_size() + 16);
    Path walk;
    walk_ = &walk;
    std::vector<std::pair<std::uint16_t, Action>> options;
    World w;
    for (std::uint64_t n = 0; n < opt_.walks; ++n) {
      w = c_.initial();
      walk.steps.clear();
      for (std::uint32_t step = 0; step < opt_.walk_length; ++step) {
        options.clear();
        std::uint16_t k = 0;
        c_.for_each_action(w, [&](const Action& a) { options.push_back({k++, a}); });
        // Deadlock is judged by expand(); pick among unblocked successors.
        std::vector<std::pair<std::uint16_t, World>> succs;
        expand(w, 0, [&](std::uint16_t index, const Action&, const World& s, const StepEffects& eff) {
          ++res_.transitions;
          const std::size_t len = c_.encode(s, buf_.data());
          const bool fresh = seen.insert(detail::fingerprint(buf_.data(), len)).second;
          check_transition(s, eff, 0, index, true);
          (void)fresh;
          World copy;
          copy.assign(s);
          succs.push_back({index, copy});
        });
        if (succs.empty()) break;
        const auto& pick = succs[rng.below(succs.size())];
        walk.steps.push_back(pick.first);
        w.assign(pick.second);
        if (walk.steps.size() > res_.depth) res_.depth = walk.steps.size();
      }
    }
    walk_ = nullptr;
    res_.states = seen.size();
    res_.complete = false;
    res_.stop_reason = "random walks never prove a property";
    res_.visited_bytes = static_cast<double>(seen.capacity() * 9);
  }

  // ---- liveness ---------------------------------------------------------------------------------------

  // Strongly connected components of the subgraph induced by `in` (Tarjan, iterative).
  void sccs(const std::vector<std::uint32_t>& verts, const std::vector<std::uint8_t>& in,
            std::vector<std::vector<std::uint32_t>>& out) {
    const std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
    for (std::uint32_t v : verts) index_[v] = none;
    std::uint32_t counter = 0;
    std::vector<std::uint32_t> stack;
    struct Frame {
      std::uint32_t v;
      std::uint64_t e;
    };
    std::vector<Frame> call;
    for (std::uint32_t root : verts) {
      if (index_[root] != none) continue;
      call.push_back({root, offsets_[root]});
      index_[root] = low_[root] = counter++;
      stack.push_back(root);
      on_stack_[root] = 1;
      while (!call.empty()) {
        Frame& f = call.back();
        if (f.e < offsets_[f.v + 1]) {
          const std::uint32_t u = csr_[f.e++].dst;
          if (!in[u]) continue;
          if (index_[u] == none) {
            index_[u] = low_[u] = counter++;
            stack.push_back(u);
            on_stack_[u] = 1;
            call.push_back({u, offsets_[u]});
          } else if (on_stack_[u]) {
            low_[f.v] = std::min(low_[f.v], index_[u]);
          }
          continue;
        }
        const std::uint32_t v = f.v;
        call.pop_back();
        if (!call.empty()) low_[call.back().v] = std::min(low_[call.back().v], low_[v]);
        if (low_[v] == index_[v]) {
          std::vector<std::uint32_t> comp;
          std::uint32_t u;
          do {
            u = stack.back();
            stack.pop_back();
            on_stack_[u] = 0;
            comp.push_back(u);
          } while (u != v);
          out.push_back(std::move(comp));
        }
      }
    }
  }

  // A fair SCC inside the vertex set: one where every label enabled somewhere in it is also taken
  // inside it. Returns its vertices, or empty.
  std::vector<std::uint32_t> find_fair_scc(std::vector<std::uint32_t> verts) {
    std::vector<std::vector<std::uint32_t>> work;
    work.push_back(std::move(verts));
    while (!work.empty()) {
      std::vector<std::uint32_t> set = std::move(work.back());
      work.pop_back();
      for (std::uint32_t v : set) in_[v] = 1;
      std::vector<std::vector<std::uint32_t>> comps;
      sccs(set, in_, comps);
      for (std::uint32_t v : set) in_[v] = 0;
      for (auto& comp : comps) {
        for (std::uint32_t v : comp) in_[v] = 1;
        bool cyclic = comp.size() > 1;
        absl::flat_hash_set<std::uint32_t> taken, enabled;
        for (std::uint32_t v : comp)
          for (std::uint64_t e = offsets_[v]; e < offsets_[v + 1]; ++e) {
            enabled.insert(csr_[e].label);
            if (in_[csr_[e].dst]) {
              taken.insert(csr_[e].label);
              if (csr_[e].dst == v) cyclic = true;
            }
          }
        if (!cyclic) {
          for (std::uint32_t v : comp) in_[v] = 0;
          continue;
        }
        bool fair = true;
        for (std::uint32_t l : enabled)
          if (!taken.contains(l)) fair = false;
        if (fair) {
          for (std::uint32_t v : comp) in_[v] = 0;
          return comp;
        }
        // Drop the states that enable a label the component never takes, and look again.
        std::vector<std::uint32_t> rest;
        for (std::uint32_t v : comp) {
          bool keep = true;
          for (std::uint64_t e = offsets_[v]; e < offsets_[v + 1] && keep; ++e)
            if (!taken.contains(csr_[e].label)) keep = false;
          if (keep) rest.push_back(v);
        }
        for (std::uint32_t v : comp) in_[v] = 0;
        if (!rest.empty() && rest.size() < comp.size()) work.push_back(std::move(rest));
      }
    }
    return {};
  }

  // The lasso through a fair SCC: the parent path to its earliest-found state, then a shortest cycle
  // back to it inside the component.
  Path lasso(const std::vector<std::uint32_t>& comp) {
    const std::uint32_t entry = *std::min_element(comp.begin(), comp.end());
    Path p = path_to(entry);
    p.cycle_start = p.steps.size();
    for (std::uint32_t v : comp) in_[v] = 1;
    absl::flat_hash_map<std::uint32_t, std::pair<std::uint32_t, std::uint16_t>> prev;  // v -> (u, action)
    std::vector<std::uint32_t> queue{entry};
    bool closed = false;
    std::uint32_t last = entry;
    std::uint16_t last_action = 0;
    for (std::size_t qi = 0; qi < queue.size() && !closed; ++qi) {
      const std::uint32_t u = queue[qi];
      for (std::uint64_t e = offsets_[u]; e < offsets_[u + 1]; ++e) {
        const std::uint32_t v = csr_[e].dst;
        if (!in_[v]) continue;
        if (v == entry) {
          closed = true;
          last = u;
          last_action = csr_[e].action;
          break;
        }
        if (prev.contains(v)) continue;
        prev[v] = {u, csr_[e].action};
        queue.push_back(v);
      }
    }
    for (std::uint32_t v : comp) in_[v] = 0;
    std::vector<std::uint16_t> cyc{last_action};
    for (std::uint32_t v = last; v != entry;) {
      const auto [u, act] = prev[v];
      cyc.push_back(act);
      v = u;
    }
    std::reverse(cyc.begin(), cyc.end());
    p.steps.insert(p.steps.end(), cyc.begin(), cyc.end());
    return p;
  }

  // What the search holds besides the visited set and the frontier (allocated sizes), plus, with the
  // liveness graph, what liveness() will allocate on top of it, so that the memory bound stops the
  // search before the liveness check could pass it: per state the CSR offsets (8 bytes), Tarjan's
  // index and low (8), its flags (2), the vertex lists (`all`, `busy`, `rest`, a component: 16) and
  // its stacks (`stack` 4, `call` 16); depth-first edges are not in source order, and stable_sort's
  // buffer holds half of them.
  std::size_t search_memory_bytes(bool graph) const {
    std::size_t b = parents_.capacity() * sizeof(detail::Parent);
    if (!graph) return b;
    b += edges_.capacity() * sizeof(detail::Edge) + busy_.capacity() * sizeof(busy_[0]);
    b += parents_.size() * 54;
    if (opt_.search != SearchKind::bfs) b += edges_.size() / 2 * sizeof(detail::Edge);
    return b;
  }

  void liveness() {
    const std::size_t n = parents_.size();
    // The edges in source order are the CSR's edge array (breadth-first search adds them in that
    // order already: no second copy).
    const auto by_src = [](const detail::Edge& a, const detail::Edge& b) { return a.src < b.src; };
    if (!std::is_sorted(edges_.begin(), edges_.end(), by_src)) std::stable_sort(edges_.begin(), edges_.end(), by_src);
    csr_ = std::move(edges_);
    edges_.clear();
    offsets_.assign(n + 1, 0);
    for (const auto& e : csr_) ++offsets_[e.src + 1];
    for (std::size_t i = 0; i < n; ++i) offsets_[i + 1] += offsets_[i];
    index_.assign(n, 0);
    low_.assign(n, 0);
    on_stack_.assign(n, 0);
    in_.assign(n, 0);
    // L2: any fair cycle through states not at rest (see liveness_mask).
    std::vector<std::uint32_t> all;
    all.reserve(n);
    for (std::uint32_t v = 0; v < n; ++v)
      if (offsets_[v + 1] > offsets_[v] && (busy_[v] & kNotAtRest)) all.push_back(v);
    const auto comp = find_fair_scc(all);
    if (!comp.empty()) report(Property::L2, lasso(comp), "a fair run cycles forever without becoming quiet");
    // L1: a fair cycle on which some robot stays busy. Only inside L2's fair cycles can it exist, but
    // the refinement differs per robot, so look per robot.
    for (RobotId r = 0; r < c_.robots() && !comp.empty(); ++r) {
      std::vector<std::uint32_t> busy;
      for (std::uint32_t v : all)
        if (busy_[v] & (1u << r)) busy.push_back(v);
      const auto c1 = find_fair_scc(busy);
      if (!c1.empty()) {
        report(Property::L1, lasso(c1), "robot " + std::to_string(r) + " stays busy forever on a fair cycle");
        break;
      }
    }
  }

  // What an incomplete breadth-first run still shows for a safety property: the bounded check.
  std::string bounded_note(Property p) const {
    const std::int64_t k = res_.checked_depth;
    if (k < 0) return {};
    if (p == Property::deadlock)
      return k == 0 ? std::string() : "no deadlock in the states within " + std::to_string(k - 1) + " steps";
    if (p == Property::S1 || p == Property::S2 || p == Property::S3)
      return "holds on every execution of up to " + std::to_string(k) + " steps";
    return {};
  }

  void finish(bool graph) {
    if (graph && res_.complete) {
      res_.edges = edges_.size();
      liveness();
    }
    const bool symmetric = c_.spec().symmetry;
    for (auto& o : res_.properties) {
      if (o.verdict == Verdict::violated) continue;
      const bool live = o.property == Property::L1 || o.property == Property::L2;
      if (live && !graph) {
        o.verdict = Verdict::unchecked;
        o.note = opt_.search == SearchKind::random ? "liveness needs an exhaustive search"
                 : compact_                        ? "liveness needs the graph, which compaction mode does not keep"
                 : symmetric                       ? "liveness is not checked on the symmetry-reduced graph"
                 : c_.spec().collect_inert         ? "liveness is not checked with inert messages collected"
                                                   : "liveness check switched off";
        continue;
      }
      if (o.property == Property::sometimes_commit) {
        if (commit_seen_) {
          o.witness = commit_path_;
          o.note = "witnessed";
        } else {
          o.verdict = res_.complete ? Verdict::violated : Verdict::incomplete;
          o.note = res_.complete ? "no reachable state commits a swap" : "no state found so far commits a swap";
        }
        continue;
      }
      if (o.property == Property::sometimes_roles_move) {
        const bool ok = symmetric ? (roles_moved_ & roles_to_move_) != 0 || roles_to_move_ == 0
                                  : (roles_moved_ & roles_to_move_) == roles_to_move_;
        if (symmetric) o.note = "under symmetry: some unpinned role (all are interchangeable) changes hands";
        if (!ok) {
          o.verdict = res_.complete ? Verdict::violated : Verdict::incomplete;
          o.note = res_.complete ? "some unpinned role never changes hands"
                                 : "some unpinned role has not changed hands in the states found so far";
        }
        continue;
      }
      if (!res_.complete) {
        o.verdict = Verdict::incomplete;
        o.note = bounded_note(o.property);
      }
    }
    bool any_violation = false, any_incomplete = false;
    for (const auto& o : res_.properties) {
      any_violation = any_violation || o.verdict == Verdict::violated;
      any_incomplete = any_incomplete || o.verdict == Verdict::incomplete;
    }
    res_.verdict = any_violation ? Verdict::violated : any_incomplete || !res_.complete ? Verdict::incomplete : Verdict::holds;
    res_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    res_.cpu_seconds = detail::cpu_now() - cpu_start_;
    res_.states_per_second = res_.seconds > 0 ? static_cast<double>(res_.states) / res_.seconds : 0;
    res_.states_per_cpu_second = res_.cpu_seconds > 0 ? static_cast<double>(res_.states) / res_.cpu_seconds : 0;
    res_.bytes_per_state = res_.states ? res_.visited_bytes / static_cast<double>(res_.states) : 0;
    res_.trace_bytes_per_state = compact_ || opt_.search == SearchKind::random ? 0.0 : static_cast<double>(sizeof(detail::Parent));
    res_.peak_memory_bytes = peak_rss_bytes();
  }

  const Cluster<NodeT>& c_;
  SearchOptions opt_;
  SearchResult res_;
  std::chrono::steady_clock::time_point start_;
  double cpu_start_ = 0;
  bool compact_ = false;
  bool keep_parents_ = true;
  std::vector<Property> stop_when_;
  std::vector<detail::Parent> parents_;
  std::vector<std::uint16_t> busy_;
  std::vector<detail::Edge> edges_, csr_;
  std::vector<std::uint64_t> offsets_;
  std::vector<std::uint32_t> index_, low_;
  std::vector<std::uint8_t> on_stack_, in_;
  std::vector<std::uint8_t> buf_;
  bool use_cache_ = false;  ///< steps go through the cache of local steps where it can serve them
  std::vector<std::unique_ptr<Scratch>> scratch_;  ///< one per search thread; [0] also the sequential parts'
  std::array<std::uint32_t, kMaxRobots> initial_roles_{};  ///< roles (below 32) each robot holds at start
  Path* walk_ = nullptr;
  bool commit_seen_ = false;
  Path commit_path_;
  std::uint32_t roles_moved_ = 0, roles_to_move_ = 0;
  std::array<RobotId, 256> initial_holder_ = [] {
    std::array<RobotId, 256> a{};
    a.fill(kNoRobot);
    return a;
  }();
};

}  // namespace roleswap::model
