// Token files as `coevo serve --tokens FILE` reads them (api::TokenTable::Parse), and the
// `authorization` metadata of a call checked against them (Authenticate); the first line is also
// read as a --listen address (IsLoopbackListen).
//
// Checks: no crash, leak or undefined behaviour; an error is INVALID_ARGUMENT naming the file and
// the line, and never quotes a token (docs/SERVICE.md, "Security"); in a table that is read, every
// line's token is its owner's, whether the call writes "Bearer" or "bearer" and spaces around the
// token, and a token with one character changed is nobody's.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_split.h"
#include "api/service/auth.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace coevo;
  const std::string text(reinterpret_cast<const char*>(data), size);
  static_cast<void>(api::IsLoopbackListen(text.substr(0, text.find('\n'))));
  // The lines as the file format has them: NAME TOKEN, blank lines and # comments skipped.
  std::vector<std::pair<std::string, std::string>> entries;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    line = absl::StripAsciiWhitespace(line);
    if (line.empty() || line.front() == '#') continue;
    std::vector<std::string> fields = absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    if (fields.size() == 2) entries.emplace_back(fields[0], fields[1]);
  }
  auto table = api::TokenTable::Parse(text, "tokens");
  if (!table.ok()) {
    fuzz::CheckError(table.status(), "TokenTable::Parse");
    fuzz::Check(table.status().code() == absl::StatusCode::kInvalidArgument && absl::StartsWith(table.status().message(), "tokens:"),
                "a token file error that names no file: " + table.status().ToString());
    // (A name is quoted as CHexEscape writes it, a byte outside A-Z a-z 0-9 . _ @ - as \xNN: a
    // token that is part of some name as quoted may show through it. The target found a name
    // whose escape "\xda" followed by its next characters spelled another line's token. A token's
    // characters are never escaped, so a token in the raw name is in the escaped one too.)
    const auto in_a_name = [&entries](const std::string& token) {
      for (const auto& entry : entries) {
        if (absl::StrContains(absl::CHexEscape(entry.first), token)) return true;
      }
      return false;
    };
    // Only what can be a token is looked for: 16 or more bearer characters (the target found a
    // "token" of form feeds and a quote that the quoted name's end spelled by chance).
    for (const auto& [name, token] : entries) {
      if (token.size() >= api::kMinTokenChars && api::IsBearerToken(token) && !in_a_name(token)) {
        fuzz::Check(!absl::StrContains(table.status().message(), token), "an error that quotes a token");
      }
    }
    return 0;
  }
  fuzz::Check(table->size() == entries.size(), "a table of another number of tokens than lines");
  for (const auto& [name, token] : entries) {
    auto owner = table->Find(token);
    fuzz::Check(owner.ok() && *owner == name, "a token that is not its line's owner's");
    for (const std::string& value : {"Bearer " + token, "bearer  " + token + " ", "BEARER " + token + "\t"}) {
      const auto found = table->Authenticate({value});
      fuzz::Check(found.ok() && *found == name, "a call with its token not authenticated: " + found.status().ToString());
    }
    std::string changed = token;
    changed[changed.size() / 2] = changed[changed.size() / 2] == 'a' ? 'b' : 'a';
    const auto other = table->Authenticate({"Bearer " + changed});
    const bool anothers = other.ok() && *other != name;  // the changed token may be another line's
    fuzz::Check(!other.ok() || anothers, "a token with a character changed is still its owner's");
    if (!other.ok()) fuzz::Check(other.status().code() == absl::StatusCode::kUnauthenticated, "not UNAUTHENTICATED");
  }
  return 0;
}
