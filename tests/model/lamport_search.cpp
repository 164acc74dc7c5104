// Searches bigger configurations than the tests can for a Lamport renaming witness (see
// lamport_check.hpp). Usage: model_lamport_search [key=value ...], keys robots initiators (bit mask)
// attempts retries resends drops dups crashes repairs variant (0 hardened, 1 paper-resend, 2
// paper-rollback) wide (0: without the wide steps) limit, gaps (1: instead, count the concrete
// attempt starts below the top by the gap they land in).
// Exit 0: exact; 1: a renamed concrete state is missing or a renamed state is extra; 2: bad arguments.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include "lamport_check.hpp"

using namespace roleswap::model;

int main(int argc, char** argv) {
  lamport_check::Config cfg;
  bool wide = true, gaps = false;
  std::size_t limit = 50'000'000;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto eq = arg.find('=');
    if (eq == std::string::npos) {
      std::fprintf(stderr, "expected key=value, got '%s'\n", argv[i]);
      return 2;
    }
    const std::string k = arg.substr(0, eq);
    char* end = nullptr;
    const unsigned long v = std::strtoul(arg.c_str() + eq + 1, &end, 0);
    if (*end != '\0') {
      std::fprintf(stderr, "bad number in '%s'\n", argv[i]);
      return 2;
    }
    const int iv = static_cast<int>(v);
    if (k == "robots") cfg.robots = iv;
    else if (k == "initiators") cfg.initiators = static_cast<std::uint32_t>(v);
    else if (k == "attempts") cfg.attempts = iv;
    else if (k == "retries") cfg.retries = iv;
    else if (k == "resends") cfg.resends = iv;
    else if (k == "drops") cfg.drops = iv;
    else if (k == "dups") cfg.dups = iv;
    else if (k == "crashes") cfg.crashes = iv;
    else if (k == "repairs") cfg.repairs = iv;
    else if (k == "wide") wide = v != 0;
    else if (k == "gaps") gaps = v != 0;
    else if (k == "variant" && v <= 2) cfg.variant = static_cast<roleswap::Variant>(v);
    else if (k == "limit") limit = v;
    else {
      std::fprintf(stderr, "unknown key '%s'\n", k.c_str());
      return 2;
    }
  }
  const std::clock_t t0 = std::clock();
  if (gaps) {
    const lamport_check::AttemptGaps g = lamport_check::attempt_gaps(cfg, limit);
    std::printf("%s: concrete %zu, attempt starts with a new value %zu, below the top into a gap of two %zu, of three or more %zu\n",
                cfg.text().c_str(), g.concrete, g.fresh_starts, g.gap_two, g.gap_three_or_more);
    return 0;
  }
  lamport_check::Result r;
  try {
    r = lamport_check::compare(cfg, wide, limit);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  const double cpu = static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC;
  std::printf("%s wide %d: renamed %zu, concrete %zu, images %zu, missing %zu, extra %zu%s (%.1f CPU s)\n",
              cfg.text().c_str(), wide ? 1 : 0, r.renamed, r.concrete, r.images, r.missing, r.extra(),
              r.complete ? "" : " [INCOMPLETE: limit reached]", cpu);
  if (r.missing) std::printf("first concrete state whose renaming is missing:\n%s", lamport_check::world_text(r.first_missing).c_str());
  return r.exact() ? 0 : 1;
}
