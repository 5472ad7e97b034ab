// Who may call a server and from where (docs/SERVICE.md, "Security"): the bearer tokens of
// `coevo serve --tokens FILE`, each held by a named owner, and the rule that plaintext is served
// on loopback addresses only. The service (service.cc) asks TokenTable who a call is from; the
// server (server.cc) refuses a plaintext --listen that is not loopback.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace coevo::api {

inline constexpr std::size_t kMinTokenChars = 16;
inline constexpr std::size_t kMaxTokenChars = 1024;
inline constexpr std::size_t kMaxOwnerNameBytes = 64;

// RFC 6750's b64token, what a token file's tokens are made of: 1*( ALPHA / DIGIT / "-" / "." /
// "_" / "~" / "+" / "/" ) *"=".
bool IsBearerToken(absl::string_view token);

// The tokens a server accepts, by the name of their owner. Only their SHA-256 digests are kept,
// and a token is looked up in time that does not depend on where it differs from any of them.
class TokenTable {
 public:
  // A token file: one `NAME TOKEN` per line, separated by spaces or tabs; blank lines and lines
  // whose first non-blank character is '#' are skipped. NAME: 1 to 64 of A-Z a-z 0-9 . _ @ -;
  // TOKEN: 16 to 1024 characters of a bearer token (RFC 6750: A-Z a-z 0-9 - . _ ~ + /, then
  // any '='). Names and tokens are unique. Errors (INVALID_ARGUMENT) start with `origin:LINE:`
  // and never quote a token.
  static absl::StatusOr<TokenTable> Parse(absl::string_view text, absl::string_view origin);
  // The file at `path`, as `coevo serve --tokens` reads it: errors start with "--tokens PATH",
  // and a file that others (not its owner or group) may read is refused.
  static absl::StatusOr<TokenTable> Read(const std::string& path);

  std::size_t size() const { return entries_.size(); }
  // The owner of `token`; NOT_FOUND if it is none of them.
  absl::StatusOr<std::string> Find(absl::string_view token) const;
  // The owner of a call from its `authorization` metadata values, which must be exactly one,
  // "Bearer TOKEN" (the scheme in any case). UNAUTHENTICATED, the message starting
  // "authorization: ", otherwise.
  absl::StatusOr<std::string> Authenticate(const std::vector<absl::string_view>& authorization) const;

 private:
  struct Entry {
    std::string name;
    std::array<unsigned char, 32> digest;  // SHA-256 of the token
  };
  std::vector<Entry> entries_;
};

// Whether a `--listen` address ("HOST:PORT", "[V6]:PORT") only takes connections from this
// machine: a host of 127.0.0.0/8, ::1 (or ::ffff:127.x.y.z) or "localhost". An empty host,
// 0.0.0.0, [::], any other name (even one that resolves to 127.0.0.1) and any other address is not.
bool IsLoopbackListen(absl::string_view listen);

// Reads a small file whose contents are for `flag` (at most 1 MiB); errors start with
// "FLAG PATH: ". `secret`: refused if others (not its owner or group) may read it.
absl::StatusOr<std::string> ReadFlagFile(const std::string& flag, const std::string& path, bool secret);

}  // namespace coevo::api
