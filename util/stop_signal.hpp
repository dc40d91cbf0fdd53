// stop_signal: SIGTERM and SIGINT ask a command to stop, the one way every command of the
// rig takes them. catch_stop_signals() installs the handler; the command's loop reads
// stop_requested() (or hands stop_flag() to code that polls it). One flag per process.
//
// The handler only stores a std::sig_atomic_t (async-signal-safe); nothing allocates.
#pragma once

#include <signal.h>

#include <csignal>

namespace rig::util {

namespace detail {
inline volatile std::sig_atomic_t g_stop_requested = 0;
inline void on_stop_signal(int) { g_stop_requested = 1; }
}  // namespace detail

// What a blocking system call that the signal arrives in does: Restart (SA_RESTART, as
// std::signal on Linux) goes on waiting; Interrupt fails with EINTR, so a blocking accept,
// recv or poll ends at once and the loop sees the flag.
enum class BlockingCalls { Restart, Interrupt };

inline void catch_stop_signals(BlockingCalls calls = BlockingCalls::Restart) {
  struct sigaction act {};
  act.sa_handler = detail::on_stop_signal;
  sigemptyset(&act.sa_mask);
  act.sa_flags = calls == BlockingCalls::Restart ? SA_RESTART : 0;
  sigaction(SIGTERM, &act, nullptr);
  sigaction(SIGINT, &act, nullptr);
}

inline bool stop_requested() { return detail::g_stop_requested != 0; }
inline const volatile std::sig_atomic_t& stop_flag() { return detail::g_stop_requested; }

}  // namespace rig::util
