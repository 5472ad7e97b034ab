// The token file, the bearer tokens of calls and the loopback rule of api/service/auth.h.
#include "api/service/auth.h"

#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"

namespace coevo::api {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr char kAlice[] = "alice-token-0123456789abcdef";
constexpr char kBob[] = "bob.token_0123456789~+/==";

std::string Refusal(absl::string_view text) {
  auto table = TokenTable::Parse(text, "tokens.txt");
  EXPECT_FALSE(table.ok()) << "accepted: " << text;
  EXPECT_EQ(table.status().code(), absl::StatusCode::kInvalidArgument);
  return std::string(table.status().message());
}

TEST(TokenTable, ReadsNameTokenLinesSkippingCommentsAndBlankLines) {
  auto table = TokenTable::Parse(absl::StrCat("# the lab's clients\n\n  alice\t", kAlice, "  \r\n", "bob ", kBob,
                                              "\n   # bob's laptop\n"),
                                 "tokens.txt");
  ASSERT_TRUE(table.ok()) << table.status();
  EXPECT_EQ(table->size(), 2u);
  EXPECT_EQ(*table->Find(kAlice), "alice");
  EXPECT_EQ(*table->Find(kBob), "bob");
  EXPECT_EQ(table->Find("alice").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(table->Find(std::string(kAlice) + "x").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(table->Find(std::string(kAlice).substr(1)).status().code(), absl::StatusCode::kNotFound);
}

TEST(TokenTable, RefusesABadLineNamingTheFileAndLine) {
  EXPECT_THAT(Refusal(absl::StrCat("alice ", kAlice, "\nbob\n")), HasSubstr("tokens.txt:2: 1 fields"));
  EXPECT_THAT(Refusal(absl::StrCat("alice ", kAlice, " extra\n")), HasSubstr("tokens.txt:1: 3 fields"));
  EXPECT_THAT(Refusal(absl::StrCat("al/ice ", kAlice, "\n")), HasSubstr("tokens.txt:1: name 'al/ice'"));
  EXPECT_THAT(Refusal(absl::StrCat(std::string(65, 'n'), " ", kAlice, "\n")), HasSubstr("must be 1 to 64"));
  // A control byte in a name is shown escaped, never raw (found by the tokens fuzz target).
  const std::string control = Refusal(absl::StrCat("al\fice ", kAlice, "\n"));
  EXPECT_THAT(control, HasSubstr("tokens.txt:1: name 'al\\x0cice'"));
  EXPECT_THAT(control, Not(HasSubstr("\f")));
}

TEST(TokenTable, RefusesShortAndMalformedTokensWithoutQuotingThem) {
  const std::string short_one = Refusal("alice short-token-15c\n");
  EXPECT_THAT(short_one, HasSubstr("tokens.txt:1: the token of alice has 15 characters: a token has 16 to 1024"));
  EXPECT_THAT(short_one, Not(HasSubstr("short-token-15c")));
  EXPECT_THAT(Refusal(absl::StrCat("alice ", std::string(1025, 'a'), "\n")), HasSubstr("has 1025 characters"));
  const std::string bad = Refusal("alice not,a;bearer:token!!\n");
  EXPECT_THAT(bad, HasSubstr("tokens.txt:1: the token of alice is not a bearer token"));
  EXPECT_THAT(bad, Not(HasSubstr("not,a;bearer")));
  EXPECT_THAT(Refusal("alice ==aaaaaaaaaaaaaaaaaaaa\n"), HasSubstr("not a bearer token"));
}

TEST(TokenTable, RefusesDuplicateNamesAndTokens) {
  EXPECT_THAT(Refusal(absl::StrCat("alice ", kAlice, "\nbob ", kBob, "\nalice y", kBob, "\n")),
              HasSubstr("tokens.txt:3: name alice already has a token (line 1)"));
  EXPECT_THAT(Refusal(absl::StrCat("alice ", kAlice, "\n#\nbob ", kAlice, "\n")),
              HasSubstr("tokens.txt:3: the token of bob is the token of line 1"));
}

TEST(TokenTable, RefusesAFileWithoutTokens) {
  EXPECT_THAT(Refusal(""), HasSubstr("tokens.txt: holds no token"));
  EXPECT_THAT(Refusal("# nobody yet\n\n"), HasSubstr("holds no token"));
}

TEST(TokenTable, AuthenticatesOneBearerTokenAndRefusesTheRest) {
  auto table = TokenTable::Parse(absl::StrCat("alice ", kAlice, "\nbob ", kBob, "\n"), "t");
  ASSERT_TRUE(table.ok());
  const std::string alice = absl::StrCat("Bearer ", kAlice);
  EXPECT_EQ(*table->Authenticate({alice}), "alice");
  EXPECT_EQ(*table->Authenticate({absl::StrCat("bearer ", kBob)}), "bob");
  auto refused = [&](std::vector<absl::string_view> values, const char* why) {
    auto who = table->Authenticate(values);
    EXPECT_EQ(who.status().code(), absl::StatusCode::kUnauthenticated) << why;
    EXPECT_THAT(std::string(who.status().message()), HasSubstr("authorization: ")) << why;
    EXPECT_THAT(std::string(who.status().message()), HasSubstr(why));
  };
  refused({}, "no token");
  refused({"Bearer wrong-token-0123456789"}, "none of this server's");
  refused({kAlice}, "not 'Bearer TOKEN'");
  refused({absl::StrCat("Basic ", kAlice)}, "not 'Bearer TOKEN'");
  refused({alice, alice}, "2 values");
}

TEST(TokenTable, ReadsAFileThatOthersCannotRead) {
  char dir[] = "/tmp/coevo-auth-XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const std::string path = std::string(dir) + "/tokens";
  std::ofstream(path) << "alice " << kAlice << "\n";
  ASSERT_EQ(chmod(path.c_str(), 0640), 0);
  auto table = TokenTable::Read(path);
  ASSERT_TRUE(table.ok()) << table.status();
  EXPECT_EQ(*table->Find(kAlice), "alice");
  ASSERT_EQ(chmod(path.c_str(), 0644), 0);
  EXPECT_THAT(std::string(TokenTable::Read(path).status().message()),
              HasSubstr(absl::StrCat("--tokens ", path, ": others may read or write it (mode 0644)")));
  std::ofstream(path) << "alice " << kAlice << "\nalice " << kBob << "\n";
  ASSERT_EQ(chmod(path.c_str(), 0600), 0);
  EXPECT_THAT(std::string(TokenTable::Read(path).status().message()),
              HasSubstr(absl::StrCat("--tokens ", path, ":2: name alice already has a token")));
  EXPECT_THAT(std::string(TokenTable::Read(path + ".missing").status().message()),
              HasSubstr(absl::StrCat("--tokens ", path, ".missing: cannot read: No such file")));
  EXPECT_THAT(std::string(TokenTable::Read(dir).status().message()), HasSubstr("not a file"));
  unlink(path.c_str());
  rmdir(dir);
}

TEST(Loopback, OnlyAddressesOfThisMachineAreLoopback) {
  for (const char* listen : {"127.0.0.1:50051", "127.0.0.1:0", "127.1.2.3:9", "localhost:50051", "LocalHost:1",
                             "[::1]:50051", "[::ffff:127.0.0.1]:1"}) {
    EXPECT_TRUE(IsLoopbackListen(listen)) << listen;
  }
  for (const char* listen : {"0.0.0.0:50051", "[::]:50051", ":50051", "10.0.0.1:50051", "192.168.1.5:1",
                             "128.0.0.1:1", "example.org:50051", "127.0.0.1.example.org:1", "localhost.example:1",
                             "[::2]:1", "[::ffff:10.0.0.1]:1", "[::1:1", "", "unix:/tmp/coevo.sock"}) {
    EXPECT_FALSE(IsLoopbackListen(listen)) << listen;
  }
}

}  // namespace
}  // namespace coevo::api
