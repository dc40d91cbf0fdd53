// The console's credential: one token per run, kept in a private file. Every request but
// the page's own static files must present it (console_server.hpp says how); the page
// gets it from the fragment of the URL tools/demo prints (#token=..., never sent to a
// server), tools/operator from the file.
//
// A token is 16 to 128 characters of [A-Za-z0-9._~-]: those travel unchanged in an HTTP
// header and in a WebSocket subprotocol name, which is how the page presents it on /ws.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace rig::planning {

constexpr std::size_t kMinConsoleTokenChars = 16, kMaxConsoleTokenChars = 128;

// Why `token` is not a usable token, if so.
std::optional<std::string> console_token_refusal(std::string_view token);

// 32 hex digits (128 bits) from the kernel's random source (getrandom); an error only when
// that source fails.
std::optional<std::string> make_console_token(std::string& token);

// Reads the token (the file's first line, trailing blanks trimmed) into `token`. Refused,
// with a message naming the file: not a regular file, readable or writable by group or
// others (as link/auth.cpp refuses a key file: `chmod 600 FILE`), not a usable token.
std::optional<std::string> read_token_file(const std::string& path, std::string& token);

// Writes `token` and a newline to a new file of mode 0600 at `path` (an existing file is
// replaced, never written through: it may be a link or another user's). Error naming it.
std::optional<std::string> write_token_file(const std::string& path, const std::string& token);

// Constant-time comparison of a presented token with the expected one.
bool token_matches(std::string_view presented, std::string_view expected);

}  // namespace rig::planning
