// exit_status: the numbers are the rig's contract with tools/demo and the tests; the
// footer names each status a command uses.
#include <gtest/gtest.h>

#include "util/exit_status.hpp"

namespace rig {
namespace {

TEST(ExitStatus, NumbersAreTheDocumentedOnes) {
  EXPECT_EQ(code(ExitStatus::Ok), 0);
  EXPECT_EQ(code(ExitStatus::BadInput), 1);
  EXPECT_EQ(code(ExitStatus::Unreachable), 2);
  EXPECT_EQ(code(ExitStatus::NotDone), 3);
  EXPECT_EQ(code(ExitStatus::CanFailure), 4);
  EXPECT_EQ(code(ExitStatus::PeerGone), 5);
}

TEST(ExitStatus, FooterListsTheCommandsStatusesInItsOrder) {
  EXPECT_EQ(exit_status_footer({{ExitStatus::Ok, "goal reached"}, {ExitStatus::Unreachable, "goal unreachable"},
                                {ExitStatus::BadInput, "bad input"}}),
            "Exit status: 0 goal reached, 2 goal unreachable, 1 bad input.\n");
}

}  // namespace
}  // namespace rig
