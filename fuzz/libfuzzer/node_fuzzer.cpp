// libFuzzer harness for one protocol node fed an arbitrary byte stream, read as a sequence of
// messages (raw, well-formed, or through the wire decoder), clock ticks, initiations and restarts.
// The node must never crash and never break its invariants after any step:
//   - the role it holds is kNoRole or inside the team's roles, and a pinned role only on its pin;
//   - its phase is a real phase, and a node that is not idle has its timer armed (never stuck);
//   - hardened: its promise (durable attempt) and incarnation never go backwards;
//   - every message it emits is from itself, for a teammate, of a type its variant uses, and
//     survives the wire: encode then decode by the receiver gives the same message back;
//   - its outputs never fill their fixed capacity (which would silently drop).
//
// Input: 3 bytes of team configuration (harness_common.hpp), 1 byte for the robot's id, then
// commands of one opcode byte and its operands (see the switch below).
#include <algorithm>

#include "harness_common.hpp"
#include "roleswap/wire.hpp"

using namespace roleswap;
using fuzzing::ByteReader;

namespace {

bool used_by(Variant v, MsgType t) {
  if (v == Variant::hardened) return true;
  return t == MsgType::lock || t == MsgType::ack_lock || t == MsgType::swap || t == MsgType::ack_swap ||
         t == MsgType::abort;
}

/// A valid complete assignment (pins respected) from a seed: a shuffled identity.
Assignment proposal_from(const TeamConfig& cfg, std::uint32_t seed) {
  SplitMix64 rng(seed);
  std::array<RobotId, kMaxRobots> order{};
  for (RobotId r = 0; r < cfg.robots; ++r) order[r] = r;
  for (std::uint8_t i = cfg.robots; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  Assignment a;
  std::size_t next = 0;
  for (RoleId role = 0; role < cfg.roles; ++role) {
    if (cfg.pinned_robot[role] != kNoRobot) {
      a[cfg.pinned_robot[role]] = role;
      continue;
    }
    while (a[order[next]] != kNoRole || std::find(cfg.pinned_robot.begin(), cfg.pinned_robot.begin() + cfg.roles,
                                                  order[next]) != cfg.pinned_robot.begin() + cfg.roles)
      ++next;
    a[order[next++]] = role;
  }
  return a;
}

struct Harness {
  TeamConfig cfg;
  Node node;
  TimeUs now = 0;
  Durable last_durable{};

  void check(const Output& out) const {
    const NodeState& s = node.state();
    ROLESWAP_FUZZ_CHECK(s.role == kNoRole || s.role < cfg.roles);
    if (s.role != kNoRole && cfg.pinned_robot[s.role] != kNoRobot) ROLESWAP_FUZZ_CHECK(cfg.pinned_robot[s.role] == s.self);
    ROLESWAP_FUZZ_CHECK(static_cast<std::uint8_t>(s.phase) <= static_cast<std::uint8_t>(Phase::rolling_back));
    if (s.phase != Phase::idle) ROLESWAP_FUZZ_CHECK(s.deadline != kNever);
    if (cfg.variant == Variant::hardened) {
      const Durable d = node.durable();
      ROLESWAP_FUZZ_CHECK(d.incarnation >= last_durable.incarnation);
      // (An empty promise, Attempt{}, is the bottom whatever its initiator field says.)
      ROLESWAP_FUZZ_CHECK(!last_durable.promised.valid() || !(d.promised < last_durable.promised));
    }
    ROLESWAP_FUZZ_CHECK(out.messages.size() < Output::kMaxMessages);
    ROLESWAP_FUZZ_CHECK(out.events.size() < Output::kMaxEvents);
    for (const Message& m : out.messages) {
      ROLESWAP_FUZZ_CHECK(m.from == s.self);
      ROLESWAP_FUZZ_CHECK(m.to < cfg.robots && m.to != s.self);
      ROLESWAP_FUZZ_CHECK(m.team == cfg.team_id);
      ROLESWAP_FUZZ_CHECK(used_by(cfg.variant, m.type));
      const Decoded d = decode(encode(m, cfg.robots), cfg);
      ROLESWAP_FUZZ_CHECK(d.ok());
      ROLESWAP_FUZZ_CHECK(d.message == m);
    }
  }
  void after(const Output& out) {
    check(out);
    last_durable = node.durable();
  }

  // A message that fits the node's situation well enough to get past its header checks often.
  Message plausible(ByteReader& in) const {
    Message m;
    const std::uint8_t type = in.u8(), from = in.u8(), which = in.u8(), extra = in.u8();
    m.type = static_cast<MsgType>(1 + type % (kMsgTypeCount - 1));
    m.from = static_cast<RobotId>(from % cfg.robots);
    if (m.from == node.self()) m.from = static_cast<RobotId>((m.from + 1) % cfg.robots);
    m.to = node.self();
    m.team = cfg.team_id;
    m.sender_incarnation = static_cast<std::uint16_t>(extra >> 6);
    const NodeState& s = node.state();
    switch (which % 4) {
      case 0: m.attempt = s.attempt; break;                 // the current attempt
      case 1: m.attempt = s.last_decided; break;            // the last decided one
      case 2: m.attempt = Attempt{s.seq + 1 + (extra & 3u), static_cast<std::uint16_t>(extra >> 6), m.from}; break;
      default: m.attempt = Attempt{s.seq > 2 ? s.seq - 2 : 0, 0, m.from}; break;  // an old one
    }
    // Keep the initiator consistent with the direction most of the time.
    if (!(which & 0x80)) m.attempt.initiator = sent_by_initiator(m.type) ? m.from : node.self();
    if (m.attempt.initiator == kNoRobot) m.attempt.initiator = m.from;
    m.role = (which & 0x40) ? kNoRole : static_cast<RoleId>(extra % cfg.roles);
    m.detail = static_cast<std::uint8_t>(m.type == MsgType::nack ? 1 + (extra & 1) : (extra >> 5) & 1);
    m.hint_seq = s.seq + (extra & 7u);
    if (m.type == MsgType::swap) m.plan = (which & 0x20) ? s.plan : proposal_from(cfg, in.u32());
    return m;
  }

  void step(ByteReader& in) {
    Output out;
    const std::uint8_t op = in.u8();
    switch (op % 9) {
      case 0: {  // a raw message: every field from the input, however wrong
        Message m;
        m.type = static_cast<MsgType>(in.u8());
        m.from = in.u8();
        m.to = (in.u8() & 1) ? node.self() : static_cast<RobotId>(in.u8());
        m.team = (in.u8() & 1) ? cfg.team_id : in.u16();
        m.sender_incarnation = in.u8();
        m.attempt = Attempt{in.u32(), in.u8(), in.u8()};
        m.role = in.u8();
        m.detail = in.u8();
        m.hint_seq = in.u32();
        for (std::size_t r = 0; r < kMaxRobots; ++r) m.plan[r] = (in.u8() & 1) ? kNoRole : static_cast<RoleId>(in.u8() % 17);
        node.receive(m, now, out);
        break;
      }
      case 1:
      case 2: node.receive(plausible(in), now, out); break;
      case 3: {  // every teammate answers the current attempt with the same type
        const std::uint8_t type = in.u8();
        for (RobotId r = 0; r < cfg.robots; ++r) {
          if (r == node.self()) continue;
          Message m;
          m.type = static_cast<MsgType>(1 + type % (kMsgTypeCount - 1));
          m.from = r;
          m.to = node.self();
          m.team = cfg.team_id;
          m.attempt = node.attempt();
          m.role = node.state().plan[r] < cfg.roles ? node.state().plan[r] : kNoRole;
          m.detail = m.type == MsgType::nack ? 1 : 0;
          if (m.type == MsgType::swap) m.plan = node.state().plan;
          out.clear();
          node.receive(m, now, out);
          after(out);
        }
        out.clear();
        break;
      }
      case 4: now += static_cast<TimeUs>(in.u16()) * 64; node.tick(now, out); break;
      case 5:  // exactly at the deadline
        if (node.deadline() != kNever) now = std::max(now, node.deadline());
        node.tick(now, out);
        break;
      case 6: {
        const std::uint8_t how = in.u8();
        Assignment proposal = proposal_from(cfg, in.u32());
        if (how & 1)  // sometimes an arbitrary (mostly invalid) one
          for (std::size_t r = 0; r < kMaxRobots; ++r) proposal[r] = in.u8();
        node.initiate(proposal, now, out);
        break;
      }
      case 7:
        node = Node::restarted(cfg, node.self(), node.durable(), in.u32(), now);
        break;
      default: {  // 44 bytes through the wire decoder (CRC fixed up so the fields are exercised)
        WireBuffer b{};
        for (auto& x : b) x = in.u8();
        b[0] = 'R';
        b[1] = 'W';
        b[2] = kWireVersion;
        const std::uint32_t crc = crc32c(b.data(), 40);
        for (int k = 0; k < 4; ++k) b[40 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (8 * k));
        const Decoded d = decode(b, cfg);
        if (d.ok() && d.message.to == node.self()) node.receive(d.message, now, out);
        break;
      }
    }
    after(out);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ByteReader in{data, size};
  const TeamConfig cfg = fuzzing::team_from(in);
  const auto self = static_cast<RobotId>(in.u8() % cfg.robots);
  Harness h{cfg, Node(cfg, self, 1), 0, {}};
  h.node = Node(h.cfg, self, 1);  // bind to the harness's own copy of the configuration
  h.last_durable = h.node.durable();
  Output none;
  h.check(none);
  for (int steps = 0; !in.empty() && steps < 4096; ++steps) h.step(in);
  return 0;
}
