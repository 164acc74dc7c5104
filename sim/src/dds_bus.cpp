#include "roleswap/sim/dds_bus.hpp"

#include <optional>
#include <stdexcept>

#include "roleswap/transport/codec.hpp"
#include "roleswap/transport/dds.hpp"
#include "roleswap/transport/names.hpp"
#include "roleswap/transport/qos.hpp"
#include "roleswap/transport/security.hpp"
#include "roleswap/wire.hpp"

namespace roleswap::sim {

namespace tr = roleswap::transport;

struct DdsBus::Impl {
  // As the transport's driver does: a robot writes in its own sender partition and reads each
  // teammate with its own reader, so that (under DDS Security, whose grants give each sender
  // partition to one robot) the reader names the sender.
  struct Robot {
    roleswap::dds::Participant participant;
    roleswap::dds::Entity publisher, topic, writer;
    std::vector<roleswap::dds::Entity> subscribers, readers;  // [sender]
    tr::Chaos chaos;
    Robot(std::uint32_t domain, const std::string& config, const TeamConfig& cfg, RobotId self,
          const tr::ChaosOptions& o, std::uint64_t seed)
        : participant(domain, config), chaos(o, seed) {
      publisher = roleswap::dds::make_publisher(
          participant, roleswap::dds::Qos().partition(tr::sender_partition(cfg.team_id, self)));
      topic = roleswap::dds::make_topic(participant, roleswap_dds_ProtocolSample_desc, tr::kProtocolTopic);
      writer = roleswap::dds::make_writer(publisher, topic, tr::qos::protocol_writer());
      subscribers.resize(cfg.robots);
      readers.resize(cfg.robots);
      for (RobotId s = 0; s < cfg.robots; ++s) {
        if (s == self) continue;
        subscribers[s] = roleswap::dds::make_subscriber(
            participant, roleswap::dds::Qos().partition(tr::sender_partition(cfg.team_id, s)));
        readers[s] = roleswap::dds::make_reader(subscribers[s], topic, tr::qos::protocol_reader());
      }
    }
  };
  TeamConfig cfg;
  std::unique_ptr<MessageBus> inner;
  std::vector<std::unique_ptr<Robot>> robots;
  BusCounters own;
  std::vector<roleswap::Message> due;
};

DdsBus::DdsBus(const TeamConfig& cfg, std::unique_ptr<MessageBus> inner, const tr::ChaosOptions& chaos,
               std::uint64_t seed, std::uint32_t domain, const std::string& secure_dir)
    : impl_(std::make_unique<Impl>()) {
  if (const char* why = chaos.check()) throw std::invalid_argument(std::string("DDS chaos: ") + why);
  impl_->cfg = cfg;
  impl_->inner = std::move(inner);
  // Never without the loopback-only configuration (BRIEF: no DDS participant without it).
  // With DDS Security added to it (never instead of it): one process has one configuration per
  // domain, so every robot's participant runs as the team's simulator identity (security.hpp).
  const std::string config =
      secure_dir.empty() ? tr::loopback_config() : tr::compose_config("", {tr::security_config(secure_dir, tr::kSimIdentity)});
  for (RobotId r = 0; r < cfg.robots; ++r) {
    try {
      impl_->robots.push_back(std::make_unique<Impl::Robot>(domain, config, cfg, r, chaos, seed ^ (0x9E37ull * (r + 1))));
    } catch (const std::exception& e) {
      throw std::runtime_error("robot " + std::to_string(r) + "'s participant: " + e.what());
    }
  }
}

DdsBus::~DdsBus() = default;

void DdsBus::send(const Message& message, TimeUs now) {
  Impl& m = *impl_;
  if (message.topic != "roleswap") return m.inner->send(message, now);
  ++m.own.sent;
  const Decoded d = decode(message.payload.data(), message.payload.size(), m.cfg);
  if (!d.ok() || message.from >= m.robots.size()) {
    ++stats_.rejected;
    return;
  }
  m.robots[message.from]->chaos.submit(d.message, now);
}

void DdsBus::receive(RobotId robot, TimeUs now, std::vector<Message>& inbox) {
  Impl& m = *impl_;
  m.inner->receive(robot, now, inbox);
  if (robot >= m.robots.size()) return;
  // Write what the chaos decorators let through by now (every sender), then take this robot's.
  for (auto& sender : m.robots) {
    m.due.clear();
    sender->chaos.take_due(now, m.due);
    for (const roleswap::Message& pm : m.due) {
      const tr::ProtocolSample s = tr::to_sample(pm, tr::robot_bit(pm.to), m.cfg.robots);
      if (dds_write(sender->writer.get(), &s) < 0)
        ++stats_.write_errors;
      else
        ++stats_.samples_written;
    }
  }
  for (RobotId sender = 0; sender < m.cfg.robots; ++sender) {
   const auto& reader = m.robots[robot]->readers[sender];
   if (!reader) continue;
   for (;;) {
    roleswap::dds::Taken<tr::ProtocolSample> batch(reader.get());
    if (batch.size() == 0) break;
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (!batch.valid(i)) continue;
      ++stats_.samples_taken;
      if (!(batch[i].to_mask & tr::robot_bit(robot))) continue;  // for a teammate
      const Decoded d = tr::from_sample(batch[i], m.cfg, robot);
      if (!d.ok() || d.message.from != sender) {  // malformed, or not from the partition's robot
        ++stats_.rejected;
        continue;
      }
      Message out;
      out.from = d.message.from;
      out.to = robot;
      out.sent = now;
      out.topic = "roleswap";
      const WireBuffer bytes = encode(d.message, m.cfg.robots);
      out.payload.assign(bytes.begin(), bytes.end());
      ++m.own.delivered;
      inbox.push_back(std::move(out));
    }
   }
  }
}

BusCounters DdsBus::counters() const {
  BusCounters c = impl_->inner->counters();
  c.sent += impl_->own.sent;
  c.delivered += impl_->own.delivered;
  std::uint64_t dropped = 0;
  for (const auto& r : impl_->robots) dropped += r->chaos.stats().dropped;
  c.dropped += dropped;
  return c;
}

}  // namespace roleswap::sim
