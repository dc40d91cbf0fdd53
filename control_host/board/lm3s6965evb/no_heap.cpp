// No dynamic memory, enforced at link time. newlib's malloc (and with it operator new,
// which libstdc++ builds on malloc, and stdio, whose first use of a stream allocates its
// buffer, as does printf's conversion of a double) gets its memory from _sbrk. This is the
// image's only _sbrk, and it calls a function that exists nowhere: the link of an image
// that reaches malloc by any path fails with
//
//   undefined reference to `rig_no_heap__malloc_new_or_stdio_reached_see_board_README'
//
// When nothing reaches malloc, --gc-sections drops _sbrk and the reference with it
// (firmware/tests: a program calling malloc, one using new, one calling printf must fail
// to link). Nor are there any of the other system calls newlib's stdio would need
// (_write, _read, _fstat ...): the console is board::console_write.
#include <sys/time.h>

#include <cstddef>
#include <new>

#include "board_internal.hpp"

namespace {

[[noreturn]] void fatal(rig::board::ResetCause cause, std::uint32_t detail) {
  rig::board::ResetRecord r;
  r.cause = cause;
  r.pc = detail;
  rig::board::record_and_reset(r);
}

}  // namespace

// Every class with a virtual destructor (HardwarePort, ActionSource ...) has a "deleting
// destructor" in its vtable, which calls operator delete; libstdc++'s would bring free()
// and with it malloc. Nothing is ever allocated, so nothing is ever deleted: these trap.
void operator delete(void*) noexcept { fatal(rig::board::ResetCause::Abort, 1); }
void operator delete(void*, std::size_t) noexcept { fatal(rig::board::ResetCause::Abort, 2); }

extern "C" {
[[noreturn]] void rig_no_heap__malloc_new_or_stdio_reached_see_board_README();

void* _sbrk(std::ptrdiff_t) { rig_no_heap__malloc_new_or_stdio_reached_see_board_README(); }

// newlib's abort() raises SIGABRT through its signal table, which it allocates.
[[noreturn]] void abort() { fatal(rig::board::ResetCause::Abort, 0); }

// libstdc++'s std::chrono clocks (the executive's deadline monitor times its ticks with
// steady_clock) read newlib's gettimeofday, which asks the system for it here: the board's
// monotonic clock, counted from init().
int _gettimeofday(struct timeval* tv, void* /*timezone*/) {
  const std::uint64_t us = rig::board::now_us();
  tv->tv_sec = static_cast<time_t>(us / 1000000);
  tv->tv_usec = static_cast<suseconds_t>(us % 1000000);
  return 0;
}

// assert() in the firmware: the message on the console, then a recorded reset (a failed
// assert is a fault). newlib's own __assert_func would print through stdio.
[[noreturn]] void __assert_func(const char* file, int line, const char* /*function*/,
                                const char* expression) {
  const auto put = [](const char* s) {
    std::size_t n = 0;
    while (s[n] != '\0') ++n;
    rig::board::console_write(s, n);
  };
  put("ASSERT ");
  put(file);
  char digits[12];
  int i = 11;
  digits[i] = '\0';
  unsigned v = line > 0 ? static_cast<unsigned>(line) : 0u;
  do { digits[--i] = static_cast<char>('0' + v % 10); v /= 10; } while (v != 0 && i > 0);
  put(":");
  put(digits + i);
  put(" ");
  put(expression);
  put("\n");
  fatal(rig::board::ResetCause::Assert, static_cast<std::uint32_t>(line));
}
}
