// stop_signal: SIGTERM and SIGINT set the one flag, a blocking call sees EINTR only when
// asked for it.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cerrno>
#include <csignal>

#include "util/stop_signal.hpp"

namespace rig::util {
namespace {

TEST(StopSignal, SigtermAndSigintSetTheFlag) {
  catch_stop_signals();
  detail::g_stop_requested = 0;
  EXPECT_FALSE(stop_requested());
  ASSERT_EQ(std::raise(SIGTERM), 0);
  EXPECT_TRUE(stop_requested());
  EXPECT_EQ(stop_flag(), 1);
  detail::g_stop_requested = 0;
  ASSERT_EQ(std::raise(SIGINT), 0);
  EXPECT_TRUE(stop_requested());
  detail::g_stop_requested = 0;
}

// A read on an empty pipe, interrupted by an alarm-sent SIGTERM: with Interrupt the read
// fails with EINTR instead of waiting on.
TEST(StopSignal, InterruptEndsABlockingCall) {
  catch_stop_signals(BlockingCalls::Interrupt);
  detail::g_stop_requested = 0;
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t self = ::getpid();
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::usleep(50'000);
    ::kill(self, SIGTERM);
    ::_exit(0);
  }
  char c;
  errno = 0;
  EXPECT_EQ(::read(fds[0], &c, 1), -1);
  EXPECT_EQ(errno, EINTR);
  EXPECT_TRUE(stop_requested());
  ::close(fds[0]);
  ::close(fds[1]);
  detail::g_stop_requested = 0;
  catch_stop_signals();
}

}  // namespace
}  // namespace rig::util
