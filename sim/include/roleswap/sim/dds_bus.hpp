// The DDS mode of chaos matches: the Hammerheads' protocol messages travel over real Cyclone DDS on
// loopback, one participant per robot (loopback-only configuration: 127.0.0.1, no multicast,
// unicast discovery), through the transport's chaos decorator (roleswap::transport::Chaos, in
// simulation time), with the physics in this one process. The coordination messages (position,
// have-ball, goalie) stay on the inner bus (a ChaosBus or a PerfectBus). Not deterministic: DDS
// delivers in wall time, and a sample is taken at the first protocol service after it arrived.
// Built only when the transport component is (ROLESWAP_BUILD_TRANSPORT).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "roleswap/config.hpp"
#include "roleswap/sim/controller.hpp"
#include "roleswap/transport/chaos.hpp"

namespace roleswap::sim {

struct DdsBusStats {
  std::uint64_t samples_written = 0, samples_taken = 0, rejected = 0, write_errors = 0;
};

class DdsBus final : public MessageBus {
 public:
  /// Creates `cfg.robots` participants on `domain` with the loopback configuration; with
  /// `secure_dir` (a team directory made by `roleswap-robot keys`) DDS Security is added to it, every
  /// participant running as DIR/sim (one identity per process: see security.hpp). Throws std::runtime_error (dds::Error) when
  /// DDS refuses or a credential file is missing.
  DdsBus(const TeamConfig& cfg, std::unique_ptr<MessageBus> inner, const transport::ChaosOptions& chaos,
         std::uint64_t seed, std::uint32_t domain, const std::string& secure_dir = "");
  ~DdsBus() override;
  void send(const Message& message, TimeUs now) override;
  void receive(RobotId robot, TimeUs now, std::vector<Message>& inbox) override;
  BusCounters counters() const override;
  const DdsBusStats& stats() const { return stats_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  DdsBusStats stats_;
};

}  // namespace roleswap::sim
