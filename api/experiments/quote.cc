#include "api/experiments/quote.h"

#include "absl/strings/str_cat.h"

namespace coevo::api {
namespace {

// The longest prefix of `text` of at most `max` bytes that ends on a character boundary.
absl::string_view Prefix(absl::string_view text, std::size_t max) {
  if (text.size() <= max) return text;
  std::size_t n = max;
  while (n > 0 && (static_cast<unsigned char>(text[n]) & 0xC0) == 0x80) --n;  // a continuation byte
  return text.substr(0, n);
}

}  // namespace

std::string Quoted(absl::string_view text, std::size_t max) {
  if (text.size() <= max) return absl::StrCat("'", text, "'");
  return absl::StrCat("'", Prefix(text, max), "\xE2\x80\xA6' (", text.size(), " bytes)");
}

std::string Capped(absl::string_view message, std::size_t max) {
  if (message.size() <= max) return std::string(message);
  return absl::StrCat(Prefix(message, max), "\xE2\x80\xA6 (", message.size(), " bytes)");
}

}  // namespace coevo::api
