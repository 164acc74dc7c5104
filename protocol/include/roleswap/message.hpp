// The protocol's messages, as values. The wire encoding is in wire.hpp.
#pragma once

#include <cstdint>

#include "roleswap/types.hpp"

namespace roleswap {

enum class MsgType : std::uint8_t {
  lock = 1,        ///< initiator -> all: lock yourself for this attempt
  ack_lock = 2,    ///< -> initiator: locked; carries the role the sender holds
  nack = 3,        ///< -> initiator (hardened): refused; carries the reason and the sender's highest attempt
  swap = 4,        ///< initiator -> all: the new assignment (paper: take it; hardened: let go of your old role)
  ack_swap = 5,    ///< -> initiator: swap applied (paper) / old role released (hardened); also "what was decided?"
  commit = 6,      ///< initiator -> all (hardened): decided; take your new role
  ack_commit = 7,  ///< -> initiator (hardened)
  abort = 8,       ///< initiator -> all: go back to the role you held before this attempt and unlock
  ack_abort = 9,   ///< -> initiator (hardened, after a roll-back)
};
inline constexpr std::uint8_t kMsgTypeCount = 10;  // 1..9 valid

inline constexpr const char* to_string(MsgType t) {
  switch (t) {
    case MsgType::lock: return "LOCK";
    case MsgType::ack_lock: return "ACKLOCK";
    case MsgType::nack: return "NACK";
    case MsgType::swap: return "SWAP";
    case MsgType::ack_swap: return "ACKSWAP";
    case MsgType::commit: return "COMMIT";
    case MsgType::ack_commit: return "ACKCOMMIT";
    case MsgType::abort: return "ABORT";
    case MsgType::ack_abort: return "ACKABORT";
  }
  return "?";
}

/// Messages that an initiator sends; the others are replies sent to an initiator.
inline constexpr bool sent_by_initiator(MsgType t) {
  return t == MsgType::lock || t == MsgType::swap || t == MsgType::commit || t == MsgType::abort;
}

/// Names one reassignment attempt. Attempts are totally ordered by (seq, initiator, incarnation):
/// seq is a Lamport counter, so a new attempt is numbered above every attempt its initiator has heard
/// of; the incarnation makes the attempts of a restarted robot distinct from its earlier life's.
struct Attempt {
  std::uint32_t seq = 0;
  std::uint16_t incarnation = 0;
  RobotId initiator = kNoRobot;

  constexpr bool valid() const { return initiator != kNoRobot; }
  friend constexpr bool operator==(const Attempt& a, const Attempt& b) {
    return a.seq == b.seq && a.incarnation == b.incarnation && a.initiator == b.initiator;
  }
  friend constexpr bool operator!=(const Attempt& a, const Attempt& b) { return !(a == b); }
  friend constexpr bool operator<(const Attempt& a, const Attempt& b) {
    if (a.seq != b.seq) return a.seq < b.seq;
    if (a.initiator != b.initiator) return a.initiator < b.initiator;
    return a.incarnation < b.incarnation;
  }
};

/// Why a NACK was sent.
enum class NackReason : std::uint8_t {
  busy = 1,   ///< locked by (or initiating) another attempt
  stale = 2,  ///< the attempt is not above the receiver's highest accepted attempt
};

/// One protocol message. Fixed size, no pointers: cheap to copy into a model checker's network.
struct Message {
  MsgType type = MsgType::lock;
  RobotId from = kNoRobot;
  RobotId to = kNoRobot;
  std::uint16_t team = 0;
  std::uint16_t sender_incarnation = 0;
  Attempt attempt{};
  /// ACKLOCK: the role the sender holds (kNoRole if none).
  RoleId role = kNoRole;
  /// NACK: a NackReason.
  std::uint8_t detail = 0;
  /// NACK: the sender's highest accepted attempt number, so that the initiator numbers above it.
  std::uint32_t hint_seq = 0;
  /// SWAP: the full new assignment.
  Assignment plan{};

  friend constexpr bool operator==(const Message& a, const Message& b) {
    return a.type == b.type && a.from == b.from && a.to == b.to && a.team == b.team &&
           a.sender_incarnation == b.sender_incarnation && a.attempt == b.attempt &&
           a.role == b.role && a.detail == b.detail && a.hint_seq == b.hint_seq && a.plan == b.plan;
  }
  friend constexpr bool operator!=(const Message& a, const Message& b) { return !(a == b); }
};

}  // namespace roleswap
