#include "roleswap/transport/cli.hpp"

#include <pthread.h>

#include <cstdio>
#include <fstream>
#include <iostream>

#include "roleswap/fuzz/fault_model.hpp"

namespace roleswap::transport {

std::optional<std::pair<TimeUs, TimeUs>> parse_delay_range(const std::string& text) {
  return fuzz::parse_ms_range(text, 60'000, /*allow_single=*/true);  // the fault model's one parser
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
