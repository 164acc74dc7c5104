// Two robots swap roles over a queue: proves the installed headers and package work.
#include <roleswap/roleswap.hpp>

#include <cstdio>
#include <deque>

int main() {
  roleswap::TeamConfig cfg;
  cfg.robots = 2;
  cfg.roles = 2;
  cfg.initial = roleswap::TeamConfig::identity_assignment(2);
  roleswap::Node a(cfg, 0, 1), b(cfg, 1, 2);
  std::deque<roleswap::Message> net;
  roleswap::Output out;
  roleswap::Assignment swapped;
  swapped[0] = 1;
  swapped[1] = 0;
  if (a.initiate(swapped, 0, out) != roleswap::Reject::none) return 1;
  for (auto& m : out.messages) net.push_back(m);
  while (!net.empty()) {
    const roleswap::Message m = net.front();
    net.pop_front();
    out.clear();
    (m.to == 0 ? a : b).receive(m, 0, out);
    for (auto& x : out.messages) net.push_back(x);
  }
  std::printf("robot 0 holds role %d, robot 1 holds role %d\n", a.role(), b.role());
  return (a.role() == 1 && b.role() == 0) ? 0 : 1;
}
