#include "planning_host/console/console_token.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "util/constant_time.hpp"

namespace rig::planning {

namespace {

std::string errno_text(const std::string& path, const char* what) {
  return path + ": " + what + ": " + std::strerror(errno);
}

bool token_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
         c == '~' || c == '-';
}

}  // namespace

std::optional<std::string> console_token_refusal(std::string_view token) {
  if (token.size() < kMinConsoleTokenChars || token.size() > kMaxConsoleTokenChars)
    return "the token must be " + std::to_string(kMinConsoleTokenChars) + " to " +
           std::to_string(kMaxConsoleTokenChars) + " characters, it has " + std::to_string(token.size());
  for (char c : token)
    if (!token_char(c)) return "the token may hold only letters, digits and . _ ~ - (make one with: od -An -tx1 -N16 /dev/urandom | tr -d ' \\n')";
  return std::nullopt;
}

std::optional<std::string> make_console_token(std::string& token) {
  std::array<unsigned char, 16> bytes{};
  std::size_t have = 0;
  while (have < bytes.size()) {
    const ssize_t r = ::getrandom(bytes.data() + have, bytes.size() - have, 0);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return std::string("getrandom: ") + std::strerror(errno);
    have += static_cast<std::size_t>(r);
  }
  static constexpr char kHex[] = "0123456789abcdef";
  token.clear();
  for (unsigned char b : bytes) {
    token += kHex[b >> 4];
    token += kHex[b & 15];
  }
  return std::nullopt;
}

std::optional<std::string> read_token_file(const std::string& path, std::string& token) {
  struct stat st{};
  if (::stat(path.c_str(), &st) != 0) return errno_text(path, "cannot read the console token file");
  if (!S_ISREG(st.st_mode)) return path + ": the console token file is not a regular file";
  if (st.st_mode & (S_IRWXG | S_IRWXO)) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return path + ": the console token file is accessible by group or others (mode " + mode +
           "); make it private: chmod 600 " + path;
  }
  std::ifstream f(path);
  if (!f) return path + ": cannot read the console token file";
  std::string line;
  std::getline(f, line);
  while (!line.empty() && (line.back() == ' ' || line.back() == '\r' || line.back() == '\t')) line.pop_back();
  if (auto why = console_token_refusal(line)) return path + ":1: " + *why;
  token = line;
  return std::nullopt;
}

std::optional<std::string> write_token_file(const std::string& path, const std::string& token) {
  if (::unlink(path.c_str()) != 0 && errno != ENOENT) return errno_text(path, "cannot replace the console token file");
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0) return errno_text(path, "cannot create the console token file");
  const std::string text = token + "\n";
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t w = ::write(fd, text.data() + done, text.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      auto err = errno_text(path, "cannot write the console token file");
      ::close(fd);
      return err;
    }
    done += static_cast<std::size_t>(w);
  }
  // The umask may have taken bits away but never adds any: 0600 or less, as asked.
  if (::close(fd) != 0) return errno_text(path, "cannot write the console token file");
  return std::nullopt;
}

bool token_matches(std::string_view presented, std::string_view expected) {
  return util::equal_constant_time(presented, expected);
}

}  // namespace rig::planning
