// Writes the seed corpus of the libFuzzer harnesses: real frames of a real team run (wire), and
// command streams that drive a node through every phase (node). Run: make_corpus OUTDIR.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "roleswap/auth.hpp"
#include "roleswap/roleswap.hpp"

using namespace roleswap;
namespace fs = std::filesystem;

namespace {
void write(const fs::path& dir, const std::string& name, const std::vector<std::uint8_t>& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                    static_cast<std::streamsize>(bytes.size()));
}
// The team header the harnesses read: robots-2, roles-1, variant.
std::vector<std::uint8_t> header(std::uint8_t robots, std::uint8_t roles, Variant v) {
  return {static_cast<std::uint8_t>(robots - 2), static_cast<std::uint8_t>(roles - 1), static_cast<std::uint8_t>(v)};
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_corpus OUTDIR\n");
    return 2;
  }
  const fs::path out(argv[1]);
  TeamKey key;
  for (std::size_t i = 0; i < key.bytes.size(); ++i) key.bytes[i] = static_cast<std::uint8_t>(i * 7 + 1);

  // wire: every message a 4-robot hardened team and a paper team send in one swap, delivered in order.
  int n = 0;
  for (const Variant v : {Variant::hardened, Variant::paper_rollback}) {
    TeamConfig cfg;
    cfg.variant = v;
    std::vector<Node> nodes;
    for (RobotId r = 0; r < 4; ++r) nodes.emplace_back(cfg, r, r + 1);
    std::vector<Message> net;
    Output o;
    Assignment p = cfg.initial;
    std::swap(p[0], p[1]);
    nodes[0].initiate(p, 0, o);
    net.assign(o.messages.begin(), o.messages.end());
    for (std::size_t i = 0; i < net.size() && i < 64; ++i) {
      const Message m = net[i];
      const WireBuffer frame = encode(m, 4);
      std::vector<std::uint8_t> w = header(4, 4, v);
      w.push_back(0);  // mode: plain
      w.insert(w.end(), frame.begin(), frame.end());
      write(out / "wire", "frame-" + std::to_string(n) + "-" + to_string(m.type), w);
      const AuthWireBuffer af = encode_authenticated(m, 4, key);
      std::vector<std::uint8_t> a = header(4, 4, v);
      a.push_back(2);  // mode: authenticated
      a.insert(a.end(), af.begin(), af.end());
      write(out / "wire", "auth-" + std::to_string(n) + "-" + to_string(m.type), a);
      ++n;
      Output r;
      nodes[m.to].receive(m, 1000, r);
      net.insert(net.end(), r.messages.begin(), r.messages.end());
    }
  }
  write(out / "wire", "truncated", {2, 3, 0, 0, 'R', 'W', 1});
  write(out / "wire", "empty", {});

  // node: command streams (see node_fuzzer.cpp for the opcodes).
  for (const Variant v : {Variant::hardened, Variant::paper_resend, Variant::paper_rollback}) {
    const std::string tag = to_string(v);
    std::vector<std::uint8_t> s = header(4, 4, v);
    s.push_back(0);                        // robot 0
    s.insert(s.end(), {6, 0, 1, 2, 3, 4}); // initiate a proposal
    s.insert(s.end(), {3, 1});             // everyone ACKLOCKs
    s.insert(s.end(), {3, 4});             // everyone ACKSWAPs
    s.insert(s.end(), {3, 6});             // everyone ACKCOMMITs
    s.insert(s.end(), {5, 5, 5});          // timers
    write(out / "node", "initiator-" + tag, s);
    std::vector<std::uint8_t> t = header(4, 4, v);
    t.push_back(2);                                  // robot 2
    t.insert(t.end(), {1, 0, 0, 2, 0});              // a LOCK from robot 0, new attempt
    t.insert(t.end(), {1, 3, 0, 0, 0, 9, 9, 9, 9});  // a SWAP of that attempt
    t.insert(t.end(), {1, 5, 0, 0, 0});              // a COMMIT of it
    t.insert(t.end(), {4, 0xFF, 0x40, 5, 7, 1, 2, 3, 4, 5});  // time passes, timer, restart
    write(out / "node", "participant-" + tag, t);
  }
  std::vector<std::uint8_t> big = header(16, 16, Variant::hardened);
  big.push_back(15);
  for (int i = 0; i < 8; ++i) big.insert(big.end(), {6, 0, static_cast<std::uint8_t>(i), 0, 0, 0, 3, 1, 3, 4, 3, 6, 5});
  write(out / "node", "team-of-16", big);
  std::printf("corpus written to %s\n", out.c_str());
  return 0;
}
