// SIGTERM and SIGINT set one flag that the programs' loops watch (they then finish what is
// pending and exit 0); SIGPIPE and SIGXFSZ are ignored (a closed pipe, or a file at its size
// limit, is a write error to report, not a death).
#pragma once

#include <atomic>
#include <csignal>

namespace mvalign {

inline std::atomic<bool>& stop_flag() {
  static std::atomic<bool> stop{false};
  return stop;
}

inline const std::atomic<bool>& stop_on_signals() {
  std::atomic<bool>& stop = stop_flag();  // made before a handler may touch it
  struct sigaction sa {};
  sa.sa_handler = [](int) { stop_flag() = true; };
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGXFSZ, SIG_IGN);
  return stop;
}

}  // namespace mvalign
