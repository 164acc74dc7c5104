// roleswap-demo: the paper's swap (section VII.B) by a scripted 4-robot team over an in-memory
// network, printed as a message sequence. The halfback (robot 1) has lost the ball near the
// opponents' goal and initiates: halfback -> forward, forward -> floater, floater -> halfback.
//
//   roleswap-demo [hardened|paper-resend|paper-rollback] [--lose-commit]
//
// Every message takes 1 ms; the monitor line after each delivery shows who holds which role and
// flags any role held twice.
#include <cstdio>
#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include "roleswap/roleswap.hpp"

namespace {

using namespace roleswap;

const char* const kRoleNames[] = {"goalie", "halfback", "floater", "forward"};

std::string role_name(RoleId r) { return r == kNoRole ? "-" : kRoleNames[r]; }

struct InFlight {
  Message msg;
  TimeUs arrives;
};

int usage() {
  std::fprintf(stderr, "usage: roleswap-demo [hardened|paper-resend|paper-rollback] [--lose-commit]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  TeamConfig cfg;
  cfg.pinned_robot[0] = 0;  // the goalie never swaps
  bool lose_commit = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "hardened") cfg.variant = Variant::hardened;
    else if (a == "paper-resend") cfg.variant = Variant::paper_resend;
    else if (a == "paper-rollback") cfg.variant = Variant::paper_rollback;
    else if (a == "--lose-commit") lose_commit = true;
    else return usage();
  }
  if (const char* bad = check_config(cfg)) {
    std::fprintf(stderr, "bad config: %s\n", bad);
    return 2;
  }

  std::vector<Node> team;
  for (RobotId r = 0; r < cfg.robots; ++r) team.emplace_back(cfg, r, 1000 + r);
  std::deque<InFlight> net;
  TimeUs now = 0;
  int shared_moments = 0;
  bool dropped_one = false;

  std::string last_line;
  auto monitor = [&] {  // prints the holdings whenever they change
    std::string line = "             roles:";
    int held[4] = {0, 0, 0, 0};
    for (const Node& n : team) {
      line += " " + std::to_string(n.self()) + "=" + role_name(n.role());
      if (n.role() != kNoRole) ++held[n.role()];
    }
    for (RoleId r = 0; r < 4; ++r)
      if (held[r] > 1) {
        line += "   <-- " + role_name(r) + " held twice";
        if (line != last_line) ++shared_moments;
      }
    if (line != last_line) std::printf("%s\n", line.c_str());
    last_line = line;
  };
  auto absorb = [&](const Node& n, const Output& out) {
    for (const Event& e : out.events) {
      if (e.kind == EventKind::role_taken || e.kind == EventKind::role_released)
        std::printf("%7.1f ms  robot %d %s %s\n", static_cast<double>(now) / 1000.0, n.self(), to_string(e.kind),
                    role_name(e.role).c_str());
      else if (e.kind != EventKind::locked && e.kind != EventKind::unlocked)
        std::printf("%7.1f ms  robot %d %s%s\n", static_cast<double>(now) / 1000.0, n.self(), to_string(e.kind),
                    e.kind == EventKind::message_rejected ? (std::string(" (") + to_string(static_cast<Reject>(e.detail)) + ")").c_str() : "");
    }
    for (const Message& m : out.messages) net.push_back({m, now + 1000});
  };

  std::printf("roleswap-demo: variant %s, 4 robots, the paper's swap initiated by the halfback\n"
              "(attempts are printed as sequence/initiator/incarnation; every message takes 1 ms)\n",
              to_string(cfg.variant));
  monitor();
  Assignment proposal;
  proposal[0] = 0;  // goalie stays
  proposal[1] = 3;  // halfback -> forward
  proposal[2] = 1;  // floater -> halfback
  proposal[3] = 2;  // forward -> floater
  Output out;
  if (team[1].initiate(proposal, now, out) != Reject::none) return 1;
  absorb(team[1], out);

  for (int step = 0; step < 10000; ++step) {
    // Next event: the earliest message arrival or timer.
    TimeUs next = kNever;
    for (const InFlight& f : net) next = std::min(next, f.arrives);
    for (const Node& n : team) next = std::min(next, n.deadline());
    if (next == kNever) break;
    now = next;
    if (!net.empty() && net.front().arrives == now) {
      const Message m = net.front().msg;
      net.pop_front();
      if (lose_commit && !dropped_one && m.to == 2 &&
          (m.type == MsgType::commit || (cfg.variant != Variant::hardened && m.type == MsgType::swap))) {
        dropped_one = true;
        std::printf("%7.1f ms  %-9s %d -> %d  LOST\n", static_cast<double>(now) / 1000.0, to_string(m.type), m.from, m.to);
        continue;
      }
      std::printf("%7.1f ms  %-9s %d -> %d  attempt %u/%u/%u%s\n", static_cast<double>(now) / 1000.0, to_string(m.type),
                  m.from, m.to, m.attempt.seq, m.attempt.initiator, m.attempt.incarnation,
                  m.type == MsgType::ack_lock ? (" holds " + role_name(m.role)).c_str() : "");
      out.clear();
      team[m.to].receive(m, now, out);
      absorb(team[m.to], out);
      monitor();
      continue;
    }
    for (Node& n : team)
      if (n.deadline() == now) {
        std::printf("%7.1f ms  robot %d timer fires (%s)\n", static_cast<double>(now) / 1000.0, n.self(), to_string(n.phase()));
        out.clear();
        n.tick(now, out);
        absorb(n, out);
        monitor();
        break;
      }
  }
  std::printf("done at %.1f ms: ", static_cast<double>(now) / 1000.0);
  for (const Node& n : team) std::printf("robot %d %s  ", n.self(), role_name(n.role()).c_str());
  std::printf("\nmoments with a role held twice: %d\n", shared_moments);
  return 0;
}
