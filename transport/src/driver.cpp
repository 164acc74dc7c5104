#include "roleswap/transport/driver.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <bit>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "roleswap/transport/coordination.hpp"
#include "roleswap/transport/dds.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/qos.hpp"
#include "roleswap/transport/security.hpp"
#include "roleswap/transport/team.hpp"

namespace roleswap::transport {

TimeUs monotonic_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

long max_rss_kb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

Percentiles percentiles(std::vector<TimeUs> v) {
  Percentiles p;
  p.count = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto rank = [&](double q) {
    auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
  };
  p.median = rank(0.5);
  p.p99 = rank(0.99);
  p.max = v.back();
  return p;
}

namespace {

// Filter run by Cyclone on delivery: a robot's reader only ever holds samples addressed to it, so
// replies to another initiator never wake it.
bool addressed_to(const void* sample, void* arg) {
  const auto* s = static_cast<const ProtocolSample*>(sample);
  const auto self = static_cast<RobotId>(reinterpret_cast<std::uintptr_t>(arg));
  return (s->to_mask & robot_bit(self)) != 0;
}

constexpr dds_attach_t kTokenWake = 1;
constexpr dds_attach_t kTokenStop = 2;
constexpr dds_attach_t kTokenMatched = 3;
constexpr dds_attach_t kTokenRoles = 4;

}  // namespace

struct Driver::Impl {
  // The driver's state is touched by the run loop and by the protocol reader's listener (which
  // Cyclone runs on its receive thread, or inside our own dds_write for a peer in this process).
  // The listener only ever try-locks, and never on the thread that holds the lock: when it cannot
  // have the lock it leaves the samples in the reader and wakes the run loop, which takes them.
  std::mutex mu;
  std::atomic<std::thread::id> owner{};
  bool running = false;     // the listener acts only between run()'s start and end
  TimeUs waiting_until = 0; // the run loop's current wake-up time (under mu)

  DriverOptions opt;
  TeamConfig cfg;  // the node points here: must outlive it
  SplitMix64 rng;
  Chaos chaos;
  std::optional<DurableFile> durable_file;
  bool restored_flag = false;  // before `node`: make_node sets it
  Node node;
  Output out;
  DriverStats stats;
  Roster roster;  // HMAC mode: refuses earlier incarnations of a sender

  // DDS, parents first (deleted in reverse order).
  dds::Participant participant;
  dds::Entity publisher, subscriber, sender_publisher;
  std::vector<dds::Entity> direct_publishers, direct_writers;  // [robot]: to that robot alone
  // [sender]: one reader per teammate, in that teammate's sender and direct partitions, so that a
  // sample's partition, which DDS Security grants to one robot only, names its sender.
  std::vector<dds::Entity> protocol_subscribers, protocol_readers;
  dds::Entity protocol_topic_w, protocol_topic_r, role_topic;
  dds::Entity protocol_writer, role_writer, role_reader;
  std::optional<Coordination> coordination;  // only when publishing positions
  dds::Entity role_condition;
  dds::GuardCondition stop_condition;
  dds::GuardCondition wake_condition;
  dds::WaitSet waitset;

  // Start-up: every teammate matched on the protocol topic both ways and heard on the role topic.
  bool ready = false;
  std::uint16_t heard = 0;
  TimeUs started_us = 0;
  TimeUs ready_at_us = kNever;
  TimeUs next_initiate_us = kNever;
  TimeUs next_position_us = kNever;

  // The user swap in flight (initiated here), for latency and outcome counting.
  bool user_swap = false;
  bool user_committed = false;
  Attempt user_attempt{};
  TimeUs user_started_us = 0;
  Assignment known{};  // the last assignment this robot knows was decided

  std::uint64_t swaps_ended = 0;
  bool finished = false;  // max_swaps reached
  TimeUs initiate_until_us = kNever;
  RoleId announced_role = 0xFE;  // nothing announced yet
  std::uint32_t announce_counter = 0;
  std::vector<Message> due;

  static Node make_node(const DriverOptions& o, const TeamConfig& cfg, std::optional<DurableFile>& file,
                        bool& restored) {
    restored = false;
    if (o.state_dir) {
      std::filesystem::create_directories(*o.state_dir);
      file.emplace(*o.state_dir, cfg.team_id, o.self, o.fsync);
      if (auto d = file->load()) {
        restored = true;
        return Node::restarted(cfg, o.self, *d, o.seed, monotonic_us());
      }
    }
    if (o.rejoin) {
      restored = true;
      return Node::restarted(cfg, o.self, Durable{}, o.seed, monotonic_us());
    }
    return Node(cfg, o.self, o.seed);
  }

  explicit Impl(DriverOptions o)
      : opt(std::move(o)), cfg(validated(opt)), rng(opt.seed ^ 0xD1B54A32D192ED03ull),
        chaos(opt.chaos, opt.chaos_seed), node(make_node(opt, cfg, durable_file, restored_flag)), roster(cfg.robots),
        participant(opt.domain_id, compose_config(opt.dds_config, opt.dds_config_add)), stop_condition(participant),
        wake_condition(participant), waitset(participant) {
    const std::string partition = team_partition(cfg.team_id);
    publisher = dds::make_publisher(participant, dds::Qos().partition(partition));
    subscriber = dds::make_subscriber(participant, dds::Qos().partition(partition));

    protocol_topic_w = dds::make_topic(participant, roleswap_dds_ProtocolSample_desc, kProtocolTopic);
    protocol_topic_r = dds::make_topic(participant, roleswap_dds_ProtocolSample_desc, kProtocolTopic);
    dds_topic_filter filter{};
    filter.mode = DDS_TOPIC_FILTER_SAMPLE_ARG;
    filter.f.sample_arg = &addressed_to;
    filter.arg = reinterpret_cast<void*>(static_cast<std::uintptr_t>(opt.self));
    dds::check(dds_set_topic_filter_extended(protocol_topic_r.get(), &filter), "dds_set_topic_filter_extended");
    sender_publisher = dds::make_publisher(participant, dds::Qos().partition(sender_partition(cfg.team_id, opt.self)));
    protocol_writer = dds::make_writer(sender_publisher, protocol_topic_w, qos::protocol_writer());
    direct_publishers.resize(cfg.robots);
    direct_writers.resize(cfg.robots);
    protocol_subscribers.resize(cfg.robots);
    protocol_readers.resize(cfg.robots);
    for (RobotId r = 0; r < cfg.robots; ++r) {
      if (r == opt.self) continue;
      direct_publishers[r] =
          dds::make_publisher(participant, dds::Qos().partition(direct_partition(cfg.team_id, opt.self, r)));
      direct_writers[r] = dds::make_writer(direct_publishers[r], protocol_topic_w, qos::protocol_writer());
      protocol_subscribers[r] = dds::make_subscriber(
          participant,
          dds::Qos().partitions(sender_partition(cfg.team_id, r), direct_partition(cfg.team_id, r, opt.self)));
      // Samples are handled on Cyclone's receive thread as they arrive: no hand-over to another
      // thread on the critical path of a swap.
      dds_listener_t* l = dds_create_listener(this);
      dds_lset_data_available(l, &Impl::on_data_available);
      const dds::Qos q = qos::protocol_reader();
      const dds_entity_t rd = dds_create_reader(protocol_subscribers[r].get(), protocol_topic_r.get(), q.get(), l);
      dds_delete_listener(l);
      protocol_readers[r] = dds::Entity(dds::check(rd, "dds_create_reader"));
    }

    role_topic = dds::make_topic(participant, roleswap_dds_RoleAnnouncement_desc, kRoleTopic);
    role_writer = dds::make_writer(publisher, role_topic, qos::role_writer());
    role_reader = dds::make_reader(subscriber, role_topic, qos::role_reader());
    if (opt.position_period_us > 0) coordination.emplace(participant, cfg, opt.self);

    role_condition = dds::make_read_condition(role_reader);
    waitset.attach(wake_condition.get(), kTokenWake);
    waitset.attach(role_condition.get(), kTokenRoles);
    waitset.attach(stop_condition.get(), kTokenStop);
    // Matching changes wake the waitset too: start-up waits on them instead of polling.
    dds::check(dds_set_status_mask(protocol_writer.get(), DDS_PUBLICATION_MATCHED_STATUS), "dds_set_status_mask");
    waitset.attach(protocol_writer.get(), kTokenMatched);
    for (const auto& w : direct_writers)
      if (w) {
        dds::check(dds_set_status_mask(w.get(), DDS_PUBLICATION_MATCHED_STATUS), "dds_set_status_mask");
        waitset.attach(w.get(), kTokenMatched);
      }
    for (const auto& rd : protocol_readers)
      if (rd) {
        dds::check(dds_set_status_mask(rd.get(), DDS_SUBSCRIPTION_MATCHED_STATUS | DDS_LIVELINESS_CHANGED_STATUS),
                   "dds_set_status_mask");
        waitset.attach(rd.get(), kTokenMatched);
      }

    known = cfg.initial;
    // A restarted node has a new incarnation: record it before anything is sent.
    if (durable_file) persist();
  }

  static TeamConfig validated(const DriverOptions& o) {
    if (const char* why = check_config(o.team)) throw std::runtime_error(std::string("team configuration: ") + why);
    if (o.self >= o.team.robots) throw std::runtime_error("robot id outside the team");
    if (const char* why = o.chaos.check()) throw std::runtime_error(std::string("chaos: ") + why);
    if (o.domain_id >= kMaxDomainId) throw std::runtime_error("domain id must be below 230");
    return o.team;
  }

  void log(const std::string& line) const {
    if (opt.log) opt.log(line);
  }

  void persist() {
    durable_file->store(node.durable());
    ++stats.persists;
  }

  void announce(bool leaving) {
    Announcement a;
    a.team = cfg.team_id;
    a.robot = opt.self;
    a.incarnation = node.incarnation();
    a.counter = announce_counter++;
    a.role = node.role();  // with `leaving`: the role held until now
    a.robots = cfg.robots;
    a.attempt = node.attempt();
    a.leaving = leaving;
    const auto s = to_sample(a);
    if (dds_write(role_writer.get(), &s) < 0) ++stats.write_errors;
    ++stats.announcements;
    announced_role = a.role;
  }

  // Everything one core step produced: announce the held role, persist, then send (in that order:
  // a released role is announced before the ACKSWAP that lets another robot take it, and the
  // durable state is on disk before any message that depends on it leaves).
  void handle(TimeUs now) {
    for (const Event& e : out.events) on_event(e, now);
    if (node.role() != announced_role) {
      ++stats.role_changes;
      log("role " + role_name(announced_role) + " -> " + role_name(node.role()) + " (attempt " +
          attempt_name(node.attempt()) + ")");
      announce(false);
    }
    if (out.persist && durable_file) persist();
    for (const Message& m : out.messages) {
      ++stats.sent;
      chaos.submit(m, now);
    }
    out.clear();
    flush(now);
  }

  // Sends what the chaos queue has due; consecutive copies of one message become one sample.
  void flush(TimeUs now) {
    due.clear();
    chaos.take_due(now, due);
    for (std::size_t i = 0; i < due.size();) {
      if (due[i].to >= cfg.robots || due[i].to == opt.self) {  // never produced by the core
        ++stats.write_errors;
        ++i;
        continue;
      }
      std::uint16_t mask = robot_bit(due[i].to);
      std::size_t j = i + 1;
      while (j < due.size() && same_but_receiver(due[i], due[j])) mask |= robot_bit(due[j++].to);
      if (opt.team_key) {
        // At most kMaxTagsPerSample receivers per sample: one tag each fits in `auth`.
        while (mask != 0) {
          std::uint16_t part = 0;
          for (std::size_t k = 0; k < kMaxTagsPerSample && mask != 0; ++k) {
            const std::uint16_t low = static_cast<std::uint16_t>(mask & -mask);
            part = static_cast<std::uint16_t>(part | low);
            mask = static_cast<std::uint16_t>(mask & ~low);
          }
          write_sample(due[i], part);
        }
      } else {
        write_sample(due[i], mask);
      }
      i = j;
    }
  }

  void write_sample(const Message& m, std::uint16_t mask) {
    ProtocolSample s = to_sample(m, mask, cfg.robots);
    SampleTags tags;
    if (opt.team_key) {
      tags = make_tags(m, mask, cfg.robots, *opt.team_key);
      attach_tags(s, tags);
    }
    const bool single = (mask & (mask - 1)) == 0;
    const dds_entity_t writer =
        single ? direct_writers[static_cast<std::size_t>(std::countr_zero(mask))].get() : protocol_writer.get();
    if (dds_write(writer, &s) < 0)
      ++stats.write_errors;
    else
      ++stats.samples_written;
  }

  static std::string role_name(RoleId r) {
    if (r == kNoRole) return "none";
    if (r == 0xFE) return "(start)";
    return std::to_string(r);
  }
  static std::string attempt_name(const Attempt& a) {
    if (!a.valid()) return "-";
    return std::to_string(a.seq) + "." + std::to_string(a.incarnation) + "@" + std::to_string(a.initiator);
  }

  void end_user_swap(TimeUs now) {
    user_swap = false;
    ++swaps_ended;
    if (opt.max_swaps > 0 && swaps_ended >= opt.max_swaps) {
      next_initiate_us = kNever;
      finished = true;
      return;
    }
    if (opt.back_to_back && ready) next_initiate_us = now;
  }

  void on_event(const Event& e, TimeUs now) {
    const bool mine = user_swap && e.attempt == user_attempt;
    switch (e.kind) {
      case EventKind::message_rejected:
        ++stats.refused[to_string(static_cast<Reject>(e.detail))];
        return;
      case EventKind::swap_started:
        if (user_swap && !mine) {  // a retry after back-off: same swap, new attempt number
          ++stats.retries;
          user_attempt = e.attempt;
        } else if (!user_swap) {
          ++stats.repairs_started;
          log("repair " + attempt_name(e.attempt) + " started");
        }
        return;
      case EventKind::swap_committed:
        if (!mine) {
          if (!user_swap) ++stats.repairs_committed;
          return;
        }
        ++stats.committed;
        user_committed = true;
        known = node.state().plan;
        log("swap " + attempt_name(e.attempt) + " committed");
        if (cfg.variant != Variant::hardened) {
          stats.latencies_us.push_back(now - user_started_us);
          end_user_swap(now);
        }
        return;
      case EventKind::swap_settled:
        if (!mine) return;
        if (e.retry && user_committed) {
          stats.latencies_us.push_back(now - user_started_us);
        } else if (user_committed) {
          ++stats.unsettled;  // decided, but not every robot acknowledged (they will ask again)
          log("swap " + attempt_name(e.attempt) + " settled without every acknowledgement");
        }
        end_user_swap(now);
        return;
      case EventKind::swap_aborted:
        if (!mine) return;
        if (!e.retry) {
          ++stats.aborted;
          log("swap " + attempt_name(e.attempt) + " aborted (cause " + std::to_string(e.detail) + ")");
          end_user_swap(now);
        }
        return;
      case EventKind::swap_rolled_back:
        if (!mine) return;
        ++stats.rolled_back;
        log("swap " + attempt_name(e.attempt) + " rolled back");
        if (cfg.variant != Variant::hardened) end_user_swap(now);
        return;
      default: return;
    }
  }

  TimeUs next_wake() const {
    TimeUs wake = std::min({node.deadline(), chaos.next_due(), next_initiate_us, next_position_us});
    if (!ready) wake = std::min(wake, ready_at_us == kNever ? started_us + opt.peer_wait_us : ready_at_us);
    return wake;
  }

  struct Hold {  // mu held by this thread, and known to be
    Impl& d;
    explicit Hold(Impl& impl) : d(impl) {
      d.mu.lock();
      d.owner.store(std::this_thread::get_id());
    }
    ~Hold() {
      d.owner.store(std::thread::id{});
      d.mu.unlock();
    }
  };

  static void on_data_available(dds_entity_t reader, void* arg) {
    auto* d = static_cast<Impl*>(arg);
    if (d->owner.load() == std::this_thread::get_id() || !d->mu.try_lock()) {
      d->wake_condition.trigger();
      return;
    }
    d->owner.store(std::this_thread::get_id());
    if (d->running) {
      d->take_protocol(monotonic_us(), reader);
      if (d->next_wake() < d->waiting_until) d->wake_condition.trigger();  // a new, earlier timer
    } else {
      d->wake_condition.trigger();
    }
    d->owner.store(std::thread::id{});
    d->mu.unlock();
  }

  void take_protocol(TimeUs now) {
    for (const auto& rd : protocol_readers)
      if (rd) take_protocol(now, rd.get());
  }
  void take_protocol(TimeUs now, dds_entity_t reader) {
    RobotId sender = kNoRobot;  // the teammate whose partitions this reader reads
    for (RobotId r = 0; r < protocol_readers.size(); ++r)
      if (protocol_readers[r].get() == reader) sender = r;
    if (sender == kNoRobot) return;
    for (;;) {
      dds::Taken<ProtocolSample> batch(reader);
      if (batch.size() == 0) return;
      for (std::size_t i = 0; i < batch.size(); ++i) {
        if (!batch.valid(i)) continue;
        const Decoded d = opt.team_key ? from_authenticated_sample(batch[i], cfg, opt.self, *opt.team_key)
                                       : from_sample(batch[i], cfg, opt.self);
        if (!d.ok()) {
          ++stats.rejected[to_string(d.error)];
          continue;
        }
        if (d.message.from != sender) {
          // Well formed, but sent in another robot's partition: under DDS Security only `sender`
          // may publish there, so this is a teammate's credential speaking for someone else.
          ++stats.rejected["impersonation"];
          continue;
        }
        if (opt.team_key) {
          const RosterVerdict v = roster.admit(d.message);
          if (v != RosterVerdict::admitted) {
            ++stats.rejected[to_string(v)];
            continue;
          }
        }
        ++stats.received;
        if (d.message.type == MsgType::swap) known = d.message.plan;
        now = monotonic_us();
        node.receive(d.message, now, out);
        handle(now);
      }
      if (batch.size() < 64) return;
    }
  }

  void take_roles() {
    dds::Taken<RoleAnnouncementSample> batch(role_reader.get());
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!batch.valid(i)) continue;
      Announcement a;
      if (from_sample(batch[i], cfg, a) != AnnouncementError::ok) continue;
      if (a.robot != opt.self) heard |= robot_bit(a.robot);
    }
  }

  void check_ready(TimeUs now) {
    if (ready) return;
    const std::uint32_t peers = cfg.robots - 1u;
    const std::uint16_t others = static_cast<std::uint16_t>(((1u << cfg.robots) - 1u) & ~robot_bit(opt.self));
    bool matched = dds::publication_matched(protocol_writer) >= peers && heard == others;
    for (RobotId r = 0; r < cfg.robots; ++r)
      if (r != opt.self && (dds::publication_matched(direct_writers[r]) < 1 ||
                            dds::subscription_matched(protocol_readers[r]) < 2))  // its broadcast and direct writers
        matched = false;
    if (matched && ready_at_us == kNever) {
      stats.startup_us = now - started_us;
      ready_at_us = now + opt.settle_us;  // let the teammates finish matching us too
      log("every teammate matched after " + std::to_string(stats.startup_us / 1000) + " ms");
    }
    const bool timed_out = now - started_us >= opt.peer_wait_us;
    if (now >= ready_at_us || timed_out) {
      ready = true;
      stats.cpu_at_ready = cpu_seconds();
      stats.ready_at_us = now;
      if (ready_at_us == kNever) log("not every teammate matched after the start-up timeout; playing anyway");
      // Announcements are only needed at start-up: stop waking up for them.
      role_condition.reset();
      role_reader.reset();
      if (opt.initiate_every_us > 0 || opt.back_to_back) next_initiate_us = now + opt.initiate_every_us;
      if (opt.initiate_for_us != kNever) initiate_until_us = now + opt.initiate_for_us;
    }
  }

  // A teammate is lost when both its protocol writers (broadcast and direct to us) are still
  // matched but not alive: it crashed or hangs. A clean exit deletes them one after the other
  // instead (alive 1 / not alive 1, then 0 / 1, then 0 / 0), which never shows two not alive.
  // Back when one is alive again; gone (no event) when none is matched any more.
  void check_liveliness() {
    Hold hold(*this);
    for (RobotId r = 0; r < protocol_readers.size(); ++r) {
      if (!protocol_readers[r]) continue;
      dds_liveliness_changed_status_t st{};
      if (dds_get_liveliness_changed_status(protocol_readers[r].get(), &st) < 0) continue;  // also re-arms it
      const bool lost = st.alive_count == 0 && st.not_alive_count >= 2;
      const bool was = (stats.lost_mask & robot_bit(r)) != 0;
      if (lost && !was) {
        stats.lost_mask = static_cast<std::uint16_t>(stats.lost_mask | robot_bit(r));
        stats.ever_lost_mask = static_cast<std::uint16_t>(stats.ever_lost_mask | robot_bit(r));
        ++stats.teammates_lost;
        log("teammate " + std::to_string(r) + " lost (no liveliness for " +
            std::to_string(qos::kLivelinessLease / 1'000'000) + " ms)");
      } else if (!lost && was && st.alive_count > 0) {
        stats.lost_mask = static_cast<std::uint16_t>(stats.lost_mask & ~robot_bit(r));
        ++stats.teammates_back;
        log("teammate " + std::to_string(r) + " alive again");
      } else if (was && st.alive_count == 0 && st.not_alive_count == 0) {
        stats.lost_mask = static_cast<std::uint16_t>(stats.lost_mask & ~robot_bit(r));  // its writers are gone
      }
    }
  }

  void maybe_initiate(TimeUs now) {
    if (now < next_initiate_us) return;
    if (now >= initiate_until_us) {
      next_initiate_us = kNever;
      return;
    }
    next_initiate_us = opt.back_to_back ? kNever : now + opt.initiate_every_us;
    if (user_swap || node.phase() != Phase::idle) {
      ++stats.initiate_refused;
      if (opt.back_to_back) next_initiate_us = now + 1000;  // a repair or someone else's attempt
      return;
    }
    const Assignment proposal = random_proposal(cfg, known, rng);
    const Reject r = node.initiate(proposal, now, out);
    if (r != Reject::none) {
      ++stats.initiate_refused;
      if (opt.back_to_back) next_initiate_us = now + 1000;
      out.clear();
      return;
    }
    ++stats.attempted;
    user_swap = true;
    user_committed = false;
    user_attempt = node.attempt();
    user_started_us = now;
    handle(now);
  }

  void publish_position(TimeUs now) {
    if (now < next_position_us) return;
    next_position_us = now + opt.position_period_us;
    PositionSample p{};
    p.time_us = now - started_us;
    // No localisation here: a robot stack publishes its own; the program shows the topic alive.
    p.location = {0.5f * static_cast<float>(opt.self), 0.0f, 0.5f * static_cast<float>(opt.self), 0.0f};
    p.heading = {1.0f, 0.0f, 1.0f, 0.0f};
    coordination->publish(p);
    coordination->take_positions();  // nothing acts on teammates' positions here; keep the reader empty
  }

  void run() {
    TimeUs end = kNever;
    {
      Hold hold(*this);
      started_us = monotonic_us();
      end = opt.run_for_us == kNever ? kNever : started_us + opt.run_for_us;
      if (opt.position_period_us > 0) next_position_us = started_us;
      log(std::string(restored_flag ? "restarted" : "started") + " as robot " + std::to_string(opt.self) +
          " of team " + std::to_string(cfg.team_id) + " (" + to_string(cfg.variant) + ", incarnation " +
          std::to_string(node.incarnation()) + ", role " + role_name(node.role()) + ")");
      announce(false);
      running = true;
    }
    for (;;) {
      TimeUs wake = kNever;
      {
        Hold hold(*this);
        TimeUs now = monotonic_us();
        if (stop_condition.triggered() || now >= end || finished) break;
        if (role_reader) take_roles();
        check_ready(now);
        take_protocol(now);  // samples the listener had to leave
        now = monotonic_us();
        node.tick(now, out);
        handle(now);
        if (ready) maybe_initiate(now);
        if (coordination) publish_position(now);
        flush(now);
        if (finished) continue;  // max_swaps reached: leave at once
        wake = std::min(next_wake(), end);
        waiting_until = wake;
      }
      const TimeUs now = monotonic_us();
      const dds_duration_t timeout = wake == kNever ? DDS_INFINITY : std::max<TimeUs>(0, wake - now) * 1000;
      const int triggered = timeout > 0 ? waitset.wait(timeout) : 1;
      dds_set_guardcondition(wake_condition.get(), false);
      // Matched-status changes must be read to re-arm their trigger.
      uint32_t st = 0;
      dds_take_status(protocol_writer.get(), &st, DDS_PUBLICATION_MATCHED_STATUS);
      for (const auto& w : direct_writers)
        if (w) dds_take_status(w.get(), &st, DDS_PUBLICATION_MATCHED_STATUS);
      for (const auto& rd : protocol_readers)
        if (rd) dds_take_status(rd.get(), &st, DDS_SUBSCRIPTION_MATCHED_STATUS);
      if (triggered > 0) check_liveliness();  // a status may have changed (not on a timer expiry)
    }
    Hold hold(*this);
    running = false;
    stats.ended_at_us = monotonic_us();
    announce(true);
    log("stopping");
  }

  ~Impl() {
    // The listener may still be running on Cyclone's thread: stop it before members go.
    for (const auto& rd : protocol_readers)
      if (rd) dds_set_listener(rd.get(), nullptr);
  }
};

Driver::Driver(DriverOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Driver::~Driver() = default;
void Driver::run() { impl_->run(); }
void Driver::request_stop() { impl_->stop_condition.trigger(); }
const Node& Driver::node() const { return impl_->node; }
const DriverStats& Driver::stats() const { return impl_->stats; }
const ChaosStats& Driver::chaos_stats() const { return impl_->chaos.stats(); }

nlohmann::json Driver::report() const {
  Impl& d = *impl_;
  Impl::Hold hold(d);
  const DriverStats& s = d.stats;
  const Percentiles p = percentiles(s.latencies_us);
  const ChaosStats& c = d.chaos.stats();
  nlohmann::json j;
  j["robot"] = d.opt.self;
  j["team"] = d.cfg.team_id;
  j["robots"] = d.cfg.robots;
  j["variant"] = to_string(d.cfg.variant);
  j["hmac"] = d.opt.team_key.has_value();
  j["seed"] = d.opt.seed;
  j["domain"] = d.opt.domain_id;
  j["incarnation"] = d.node.incarnation();
  j["role"] = d.node.role() == kNoRole ? nlohmann::json(nullptr) : nlohmann::json(d.node.role());
  j["phase"] = to_string(d.node.phase());
  j["startup_ms"] = s.startup_us < 0 ? nlohmann::json(nullptr) : nlohmann::json(static_cast<double>(s.startup_us) / 1000.0);
  j["swaps"] = {{"attempted", s.attempted}, {"committed", s.committed}, {"aborted", s.aborted},
                {"rolled_back", s.rolled_back}, {"unsettled", s.unsettled}, {"retries", s.retries},
                {"initiate_refused", s.initiate_refused},
                {"repairs", {{"started", s.repairs_started}, {"committed", s.repairs_committed}}}};
  j["messages"] = {{"sent", s.sent}, {"samples_written", s.samples_written}, {"write_errors", s.write_errors},
                   {"received", s.received}, {"rejected", s.rejected}, {"refused", s.refused}};
  j["chaos"] = {{"loss", d.opt.chaos.loss}, {"duplicate", d.opt.chaos.duplicate}, {"reorder", d.opt.chaos.reorder},
                {"delay_us", {d.opt.chaos.delay_min_us, d.opt.chaos.delay_max_us}}, {"seed", d.opt.chaos_seed},
                {"dropped", c.dropped}, {"duplicated", c.duplicated}, {"reordered", c.reordered},
                {"delayed", c.delayed}};
  j["swap_latency_us"] = {{"median", p.median}, {"p99", p.p99}, {"max", p.max}, {"count", p.count}};
  j["phases"] = d.cfg.variant == Variant::hardened ? 3 : 2;
  const auto ids = [&](std::uint16_t mask) {
    std::vector<int> v;
    for (RobotId r = 0; r < d.cfg.robots; ++r)
      if (mask & robot_bit(r)) v.push_back(r);
    return v;
  };
  j["liveliness"] = {{"lease_ms", qos::kLivelinessLease / 1'000'000}, {"lost_events", s.teammates_lost},
                     {"back_events", s.teammates_back}, {"lost_now", ids(s.lost_mask)},
                     {"ever_lost", ids(s.ever_lost_mask)}};
  j["role_changes"] = s.role_changes;
  j["announcements"] = s.announcements;
  j["persists"] = s.persists;
  j["cpu_seconds"] = cpu_seconds();
  // After start-up (DDS initialisation and discovery cost a few tens of ms of CPU once).
  const double played = s.ready_at_us > 0 && s.ended_at_us > s.ready_at_us
                            ? static_cast<double>(s.ended_at_us - s.ready_at_us) / 1e6 : 0.0;
  j["cpu_after_startup"] = {{"seconds", played > 0 ? cpu_seconds() - s.cpu_at_ready : 0.0},
                            {"wall_seconds", played},
                            {"percent", played > 0 ? 100.0 * (cpu_seconds() - s.cpu_at_ready) / played : 0.0}};
  j["max_rss_kb"] = max_rss_kb();
  return j;
}

}  // namespace roleswap::transport
