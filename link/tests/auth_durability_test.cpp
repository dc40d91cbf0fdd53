// The epoch counter's rename is durable (issue 26): after writing the new counter to a temp
// file, fsync-ing it and renaming it over the old one, next_auth_epoch() fsyncs the
// directory too — without that a power cut can bring the old directory entry, and with it
// an epoch already used under the key, back. Linked with -Wl,--wrap=fsync: every fsync(2)
// of rig_link in this binary passes through __wrap_fsync, which records what it was
// called on (/proc/self/fd) before doing it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "link/auth.hpp"

namespace {
std::vector<std::string> g_fsynced;  // paths, in call order
}  // namespace

extern "C" int __real_fsync(int fd);
extern "C" int __wrap_fsync(int fd) {
  char path[PATH_MAX] = {};
  const std::string link = "/proc/self/fd/" + std::to_string(fd);
  const ssize_t n = ::readlink(link.c_str(), path, sizeof path - 1);
  g_fsynced.push_back(n > 0 ? std::string(path, static_cast<std::size_t>(n)) : "?");
  return __real_fsync(fd);
}

namespace rig::link {
namespace {

TEST(LinkAuthDurability, TheEpochCountersDirectoryIsSyncedAfterTheRename) {
  char tmpl[] = "/tmp/rig-auth-durable-XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::filesystem::path dir = std::filesystem::canonical(tmpl);
  const std::string counter = (dir / "link.key.planner.epoch").string();
  std::uint16_t e = 0;
  g_fsynced.clear();
  ASSERT_EQ(next_auth_epoch(counter, e), std::nullopt);
  EXPECT_EQ(e, 1);
  // The temp file first (its contents), then the directory (the rename).
  ASSERT_GE(g_fsynced.size(), 2u);
  EXPECT_EQ(g_fsynced.front(), counter + ".tmp");
  EXPECT_EQ(g_fsynced.back(), dir.string()) << "the directory was not synced after the rename";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rig::link
