#include "api/service/auth.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <openssl/crypto.h>
#include <openssl/sha.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "api/experiments/quote.h"

namespace coevo::api {
namespace {

constexpr std::size_t kMaxFlagFileBytes = 1 << 20;

std::array<unsigned char, 32> Sha256(absl::string_view text) {
  std::array<unsigned char, 32> digest;
  SHA256(reinterpret_cast<const unsigned char*>(text.data()), text.size(), digest.data());
  return digest;
}

bool IsNameChar(char c) { return absl::ascii_isalnum(c) || c == '.' || c == '_' || c == '@' || c == '-'; }

}  // namespace

bool IsBearerToken(absl::string_view token) {
  std::size_t i = 0;
  while (i < token.size() && (absl::ascii_isalnum(token[i]) || absl::string_view("-._~+/").find(token[i]) !=
                                                                      absl::string_view::npos)) {
    ++i;
  }
  if (i == 0) return false;
  while (i < token.size() && token[i] == '=') ++i;
  return i == token.size();
}

absl::StatusOr<TokenTable> TokenTable::Parse(absl::string_view text, absl::string_view origin) {
  TokenTable table;
  std::map<std::string, int> name_lines;
  std::map<std::array<unsigned char, 32>, int> token_lines;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    const std::string at = absl::StrCat(origin, ":", line_number, ": ");
    line = absl::StripAsciiWhitespace(line);  // a CR of CRLF included
    if (line.empty() || line.front() == '#') continue;
    std::vector<absl::string_view> fields = absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    if (fields.size() != 2) {
      return absl::InvalidArgumentError(
          absl::StrCat(at, fields.size(), " fields where a line is NAME TOKEN (or a # comment)"));
    }
    const absl::string_view name = fields[0];
    const absl::string_view token = fields[1];
    if (name.size() > kMaxOwnerNameBytes || !std::all_of(name.begin(), name.end(), IsNameChar)) {
      // Escaped (a control byte as \x0c), so that the message is readable and holds only the name.
      return absl::InvalidArgumentError(absl::StrCat(at, "name ", Quoted(absl::CHexEscape(name)), ": must be 1 to ", kMaxOwnerNameBytes,
                                                     " of A-Z a-z 0-9 . _ @ -"));
    }
    if (token.size() < kMinTokenChars || token.size() > kMaxTokenChars) {
      return absl::InvalidArgumentError(absl::StrCat(at, "the token of ", name, " has ", token.size(),
                                                     " characters: a token has ", kMinTokenChars, " to ",
                                                     kMaxTokenChars, " (openssl rand -hex 32 makes one)"));
    }
    if (!IsBearerToken(token)) {
      return absl::InvalidArgumentError(absl::StrCat(
          at, "the token of ", name, " is not a bearer token: A-Z a-z 0-9 - . _ ~ + / then any '='"));
    }
    if (auto seen = name_lines.find(std::string(name)); seen != name_lines.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat(at, "name ", name, " already has a token (line ", seen->second, "): one token a name"));
    }
    const auto digest = Sha256(token);
    if (auto seen = token_lines.find(digest); seen != token_lines.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat(at, "the token of ", name, " is the token of line ", seen->second, ": tokens are unique"));
    }
    name_lines[std::string(name)] = line_number;
    token_lines[digest] = line_number;
    table.entries_.push_back({std::string(name), digest});
  }
  if (table.entries_.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(origin, ": holds no token (a line is NAME TOKEN)"));
  }
  return table;
}

absl::StatusOr<TokenTable> TokenTable::Read(const std::string& path) {
  auto text = ReadFlagFile("--tokens", path, /*secret=*/true);
  if (!text.ok()) return text.status();
  return Parse(*text, absl::StrCat("--tokens ", path));
}

absl::StatusOr<std::string> TokenTable::Find(absl::string_view token) const {
  const auto digest = Sha256(token);
  // Every entry compared, each in constant time: no early exit.
  const Entry* found = nullptr;
  for (const Entry& e : entries_) {
    if (CRYPTO_memcmp(e.digest.data(), digest.data(), digest.size()) == 0) found = &e;
  }
  if (found == nullptr) return absl::NotFoundError("no such token");
  return found->name;
}

absl::StatusOr<std::string> TokenTable::Authenticate(const std::vector<absl::string_view>& authorization) const {
  if (authorization.empty()) {
    return absl::UnauthenticatedError(
        "authorization: no token; this server wants 'authorization: Bearer TOKEN' metadata on every call "
        "(coevo --token-file FILE, Client(token=...))");
  }
  if (authorization.size() > 1) {
    return absl::UnauthenticatedError(
        absl::StrCat("authorization: ", authorization.size(), " values where a call has one"));
  }
  absl::string_view value = authorization.front();
  constexpr absl::string_view kScheme = "bearer ";
  if (value.size() < kScheme.size() || !absl::EqualsIgnoreCase(value.substr(0, kScheme.size()), kScheme)) {
    return absl::UnauthenticatedError("authorization: not 'Bearer TOKEN'");
  }
  auto owner = Find(absl::StripAsciiWhitespace(value.substr(kScheme.size())));
  if (!owner.ok()) return absl::UnauthenticatedError("authorization: the token is none of this server's");
  return owner;
}

bool IsLoopbackListen(absl::string_view listen) {
  std::string host;
  if (absl::StartsWith(listen, "[")) {
    const std::size_t close = listen.find(']');
    if (close == absl::string_view::npos) return false;
    host = std::string(listen.substr(1, close - 1));
  } else {
    const std::size_t colon = listen.rfind(':');
    host = std::string(colon == absl::string_view::npos ? listen : listen.substr(0, colon));
  }
  if (absl::EqualsIgnoreCase(host, "localhost")) return true;
  in_addr v4;
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6;
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
  }
  return false;
}

absl::StatusOr<std::string> ReadFlagFile(const std::string& flag, const std::string& path, bool secret) {
  const std::string at = absl::StrCat(flag, " ", path, ": ");
  struct stat info;
  if (::stat(path.c_str(), &info) != 0) {
    return absl::InvalidArgumentError(absl::StrCat(at, "cannot read: ", std::strerror(errno)));
  }
  if (!S_ISREG(info.st_mode)) return absl::InvalidArgumentError(absl::StrCat(at, "not a file"));
  if (info.st_size > static_cast<off_t>(kMaxFlagFileBytes)) {
    return absl::InvalidArgumentError(absl::StrCat(at, info.st_size, " bytes: more than the ", kMaxFlagFileBytes,
                                                   " such a file may have"));
  }
  if (secret && (info.st_mode & (S_IROTH | S_IWOTH)) != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%sothers may read or write it (mode %04o): it holds secrets; chmod o-rw (or 600) it", at,
        info.st_mode & 07777));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::InvalidArgumentError(absl::StrCat(at, "cannot read: ", std::strerror(errno)));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return absl::InvalidArgumentError(absl::StrCat(at, "cannot read"));
  return text.str();
}

}  // namespace coevo::api
