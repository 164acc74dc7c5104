#include "roleswap/transport/cli.hpp"

#include <pthread.h>

#include <cstdio>
#include <fstream>
#include <iostream>

namespace roleswap::transport {

namespace {
std::optional<TimeUs> parse_ms(const std::string& s) {
  if (s.empty() || s.size() > 9) return std::nullopt;
  TimeUs v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + (c - '0');
  }
  if (v > 60'000) return std::nullopt;
  return v * 1000;
}
}  // namespace

std::optional<std::pair<TimeUs, TimeUs>> parse_delay_range(const std::string& text) {
  const auto dots = text.find("..");
  if (dots == std::string::npos) {
    auto v = parse_ms(text);
    if (!v) return std::nullopt;
    return std::make_pair(*v, *v);
  }
  auto lo = parse_ms(text.substr(0, dots));
  auto hi = parse_ms(text.substr(dots + 2));
  if (!lo || !hi || *hi < *lo) return std::nullopt;
  return std::make_pair(*lo, *hi);
}

std::optional<Variant> parse_variant(const std::string& text) {
  for (Variant v : {Variant::hardened, Variant::paper_resend, Variant::paper_rollback})
    if (text == to_string(v)) return v;
  return std::nullopt;
}

void SignalWaiter::block_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

SignalWaiter::SignalWaiter(std::function<void()> on_signal) {
  block_signals();
  thread_ = std::thread([this, fn = std::move(on_signal)] {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    int sig = 0;
    if (sigwait(&set, &sig) == 0 && !done_) {
      received_ = sig;
      fn();
    }
  });
}

SignalWaiter::~SignalWaiter() {
  done_ = true;
  // Wake the waiting thread with a signal it consumes itself.
  pthread_kill(thread_.native_handle(), SIGTERM);
  thread_.join();
}

bool write_text(const std::string& path, const std::string& text) {
  if (path == "-") {
    std::cout << text << std::endl;
    return static_cast<bool>(std::cout);
  }
  std::ofstream out(path);
  out << text << '\n';
  return static_cast<bool>(out);
}

}  // namespace roleswap::transport
