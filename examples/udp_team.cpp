// roleswap-udp-team: the controller loop a user writes around the core, with their own network and
// clock. Four robots, each a thread with its own UDP socket on 127.0.0.1, swap roles a few times.
// Nothing here is roleswap's: sockets, poll() and std::chrono::steady_clock are the host's; the
// core only sees bytes, times and proposals.
//
//   roleswap-udp-team [--port-base P] [--swaps K]      (loopback only)
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "roleswap/roleswap.hpp"

namespace {

using namespace roleswap;
using Clock = std::chrono::steady_clock;

TimeUs now_us(Clock::time_point start) {
  return std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - start).count();
}

std::mutex print_mutex;
std::atomic<int> committed{0};

void robot_loop(const TeamConfig& cfg, RobotId self, int port_base, int swaps, Clock::time_point start) {
  const int sock = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // loopback only
  addr.sin_port = htons(static_cast<std::uint16_t>(port_base + self));
  if (sock < 0 || bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    std::perror("bind");
    std::exit(1);
  }
  Node node(cfg, self, 0x5eed + self);
  Durable stable = node.durable();  // stands in for a file on the robot's disk
  Output out;
  int initiated = 0;
  TimeUs next_initiate = 200'000 + 50'000 * self;

  auto flush = [&] {
    if (out.persist) stable = node.durable();  // persist before sending
    for (const Message& m : out.messages) {
      const WireBuffer bytes = encode(m, cfg.robots);
      sockaddr_in to = addr;
      to.sin_port = htons(static_cast<std::uint16_t>(port_base + m.to));
      sendto(sock, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
    }
    for (const Event& e : out.events) {
      if (e.kind == EventKind::swap_committed) ++committed;
      if (e.kind == EventKind::role_taken || e.kind == EventKind::swap_committed || e.kind == EventKind::swap_aborted) {
        std::lock_guard<std::mutex> lock(print_mutex);
        std::printf("%8.3f s  robot %d  %s %s\n", static_cast<double>(now_us(start)) / 1e6, self, to_string(e.kind),
                    e.kind == EventKind::role_taken ? std::to_string(e.role).c_str() : "");
      }
    }
    out.clear();
  };

  const TimeUs end = 200'000 + static_cast<TimeUs>(swaps) * 400'000 + 1'000'000;
  while (now_us(start) < end) {
    // Sleep until a datagram arrives or the core's deadline (or our own initiation time) passes.
    const TimeUs wake = std::min(node.deadline(), self == 1 || self == 2 ? next_initiate : kNever);
    const TimeUs wait = std::max<TimeUs>(0, std::min(wake, end) - now_us(start));
    pollfd p{sock, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>((wait + 999) / 1000)) > 0) {
      std::uint8_t buf[128];
      const ssize_t n = recv(sock, buf, sizeof buf, 0);
      const Decoded d = decode(buf, n > 0 ? static_cast<std::size_t>(n) : 0, cfg);
      if (d.ok()) node.receive(d.message, now_us(start), out);  // else: count d.error and drop
    }
    node.tick(now_us(start), out);
    // Robots 1 and 2 take turns proposing the paper's rotation of the three swappable roles.
    if ((self == 1 || self == 2) && now_us(start) >= next_initiate && initiated < swaps / 2) {
      Assignment proposal;
      proposal[0] = 0;
      for (RobotId r = 1; r < 4; ++r) proposal[r] = static_cast<RoleId>(1 + (r % 3));
      if (node.role() != kNoRole && node.initiate(proposal, now_us(start), out) == Reject::none) ++initiated;
      next_initiate = now_us(start) + 400'000;
    }
    flush();
  }
  close(sock);
}

}  // namespace

int main(int argc, char** argv) {
  int port_base = 47400, swaps = 4;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--port-base")) port_base = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--swaps")) swaps = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: roleswap-udp-team [--port-base P] [--swaps K]\n");
      return 2;
    }
  }
  if (port_base < 1024 || port_base > 65000 || swaps < 0 || swaps > 100) {
    std::fprintf(stderr, "port base must be in 1024..65000 and swaps in 0..100\n");
    return 2;
  }
  TeamConfig cfg;
  cfg.pinned_robot[0] = 0;
  const auto start = Clock::now();
  std::vector<std::thread> robots;
  for (RobotId r = 0; r < cfg.robots; ++r) robots.emplace_back(robot_loop, std::cref(cfg), r, port_base, swaps, start);
  for (auto& t : robots) t.join();
  std::printf("swaps committed: %d\n", committed.load());
  return committed.load() > 0 ? 0 : 1;
}
