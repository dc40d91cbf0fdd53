#include "link/auth.hpp"

#include "link/can_id.hpp"

#include <fcntl.h>
#include <sodium.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace rig::link {

// The MAC itself is link/auth_mac.cpp's (freestanding SipHash-2-4, link/siphash.hpp),
// the same function as libsodium's crypto_shorthash (link/tests/siphash_test.cpp).
static_assert(kAuthKeyBytes == crypto_shorthash_KEYBYTES);
static_assert(kMacBytes <= crypto_shorthash_BYTES);

namespace {

std::string errno_text(const std::string& path, const char* what) {
  return path + ": " + what + ": " + std::strerror(errno);
}

// Closes the descriptor on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::optional<std::string> load_auth_key(const std::string& path, AuthKey& out) {
  Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) return errno_text(path, "cannot open the key file");
  struct stat st{};
  if (::fstat(f.fd, &st) != 0) return errno_text(path, "cannot stat the key file");
  if (!S_ISREG(st.st_mode)) return path + ": the key file is not a regular file";
  if (st.st_mode & (S_IRWXG | S_IRWXO)) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return path + ": the key file is accessible by group or others (mode " + mode +
           "); make it private: chmod 600 " + path;
  }
  if (st.st_size != static_cast<off_t>(kAuthKeyBytes))
    return path + ": the key file must hold exactly " + std::to_string(kAuthKeyBytes) +
           " raw bytes, it holds " + std::to_string(st.st_size) +
           " (make one with: head -c 16 /dev/urandom > KEY)";
  std::size_t have = 0;
  while (have < kAuthKeyBytes) {
    const ssize_t r = ::read(f.fd, out.bytes.data() + have, kAuthKeyBytes - have);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return errno_text(path, "cannot read the key file");
    have += static_cast<std::size_t>(r);
  }
  if (sodium_init() < 0) return path + ": libsodium failed to initialise";
  return std::nullopt;
}

std::string auth_epoch_path(const std::string& key_path, bool planner, std::uint8_t node) {
  return key_path + (planner ? std::string(".planner") : ".node" + std::to_string(node)) + ".epoch";
}

// The directory that holds `path`, for the fsync that makes a rename in it durable.
std::string directory_of(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::optional<std::string> next_auth_epoch(const std::string& path, std::uint16_t& epoch) {
  // Two hosts started at once on one key and role must not both read epoch n and both take
  // n + 1: the read, the write and the rename happen under an exclusive lock on a file
  // beside the counter (flock(2); released when the descriptor closes, or the process dies).
  const std::string lock_path = path + ".lock";
  Fd lock{::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600)};
  if (lock.fd < 0) return errno_text(lock_path, "cannot open the epoch counter's lock");
  while (::flock(lock.fd, LOCK_EX) != 0)
    if (errno != EINTR) return errno_text(lock_path, "cannot lock the epoch counter");
  unsigned long last = 0;
  if (std::FILE* in = std::fopen(path.c_str(), "r")) {
    char buf[32] = {};
    const std::size_t n = std::fread(buf, 1, sizeof buf - 1, in);
    std::fclose(in);
    char* end = nullptr;
    errno = 0;
    last = std::strtoul(buf, &end, 10);
    if (n == 0 || end == buf || errno != 0 || (*end != '\n' && *end != '\0') || last == 0 ||
        last > kLastAuthEpoch)
      return path + ": not an epoch counter (want one decimal number 1.." +
             std::to_string(kLastAuthEpoch) + " and a newline)";
  } else if (errno != ENOENT) {
    return errno_text(path, "cannot read the epoch counter");
  }
  if (last == kLastAuthEpoch)
    return path + ": the epoch counter is exhausted (" + std::to_string(kLastAuthEpoch) +
           " starts under this key): provision a new key, then delete this file";
  const std::string text = std::to_string(last + 1) + "\n";
  const std::string tmp = path + ".tmp";
  {
    Fd out{::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600)};
    if (out.fd < 0) return errno_text(tmp, "cannot write the epoch counter");
    if (::write(out.fd, text.data(), text.size()) != static_cast<ssize_t>(text.size()) ||
        ::fsync(out.fd) != 0)
      return errno_text(tmp, "cannot write the epoch counter");
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) return errno_text(path, "cannot replace the epoch counter");
  // The rename is durable only once its directory is: after a power cut the old counter
  // could come back, and with it an epoch already used under the key.
  const std::string dir = directory_of(path);
  Fd d{::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC)};
  if (d.fd < 0 || ::fsync(d.fd) != 0) return errno_text(dir, "cannot make the epoch counter's directory durable");
  epoch = static_cast<std::uint16_t>(last + 1);
  return std::nullopt;
}

}  // namespace rig::link
