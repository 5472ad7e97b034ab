#include "api/experiments/quote.h"

#include <gtest/gtest.h>

namespace coevo::api {
namespace {

TEST(Quoted, KeepsAShortStringWholeAndCutsALongOneWithItsLength) {
  EXPECT_EQ(Quoted("exp-1"), "'exp-1'");
  EXPECT_EQ(Quoted(std::string(64, 'a')), "'" + std::string(64, 'a') + "'");
  EXPECT_EQ(Quoted(std::string(1 << 20, 'a')), "'" + std::string(64, 'a') + "\xE2\x80\xA6' (1048576 bytes)");
}

TEST(Quoted, NeverSplitsAUtf8Character) {
  // 63 ASCII bytes then a 2-byte character straddling the 64-byte cut: it is left out whole.
  const std::string text = std::string(63, 'a') + "\xC3\xA9" + "tail";
  EXPECT_EQ(Quoted(text), "'" + std::string(63, 'a') + "\xE2\x80\xA6' (69 bytes)");
}

TEST(Capped, CutsAMessageOverTheLimitAndSaysHowLongItWas) {
  EXPECT_EQ(Capped("short"), "short");
  const std::string cut = Capped(std::string(5000, 'm'));
  EXPECT_EQ(cut, std::string(1024, 'm') + "\xE2\x80\xA6 (5000 bytes)");
}

}  // namespace
}  // namespace coevo::api
