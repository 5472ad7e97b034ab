// Request-supplied text in error messages, kept short: a message goes back in a gRPC header
// (the default client refuses one over 8 KB as RESOURCE_EXHAUSTED about metadata, hiding the
// real code), and an error should never cost more than the request that caused it.
#pragma once

#include <cstddef>
#include <string>

#include "absl/strings/string_view.h"

namespace coevo::api {

inline constexpr std::size_t kMaxQuotedBytes = 64;
inline constexpr std::size_t kMaxMessageBytes = 1024;

// `text` in quotes if at most `max` bytes, else its first `max` bytes (never splitting a UTF-8
// character), an ellipsis and its length: 'exp-1' or 'aaaa…' (1048576 bytes).
std::string Quoted(absl::string_view text, std::size_t max = kMaxQuotedBytes);

// `message` itself if at most `max` bytes, else cut the same way with its length appended.
std::string Capped(absl::string_view message, std::size_t max = kMaxMessageBytes);

}  // namespace coevo::api
