// Bearer-token scopes and the loopback-only default.
#include "server/http/access.hpp"

#include <gtest/gtest.h>

namespace colonflat::server {
namespace {

TEST(Access, WithoutTokensOnlyLoopbackClientsAreServed) {
  const AccessPolicy open;
  EXPECT_EQ(open.check("GET", "", "127.0.0.1"), 0);
  EXPECT_EQ(open.check("POST", "", "::1"), 0);
  EXPECT_EQ(open.check("GET", "", "10.1.2.3"), 403);
}

TEST(Access, ReadTokensViewWriteTokensAlsoChange) {
  AccessPolicy p;
  p.read_tokens = {"reader-secret"};
  p.write_tokens = {"writer-secret"};
  EXPECT_EQ(p.check("GET", "Bearer reader-secret", "10.1.2.3"), 0);
  EXPECT_EQ(p.check("POST", "Bearer reader-secret", "10.1.2.3"), 403);
  EXPECT_EQ(p.check("DELETE", "Bearer writer-secret", "10.1.2.3"), 0);
  EXPECT_EQ(p.check("GET", "Bearer writer-secret", "127.0.0.1"), 0);
  EXPECT_EQ(p.check("GET", "", "127.0.0.1"), 401);  // tokens configured: loopback needs one too
  EXPECT_EQ(p.check("GET", "Bearer reader-secreT", "127.0.0.1"), 401);
  EXPECT_EQ(p.check("GET", "Basic reader-secret", "127.0.0.1"), 401);
}

TEST(Access, ConstantTimeEqualityIsEquality) {
  EXPECT_TRUE(constant_time_equal("abc", "abc"));
  EXPECT_FALSE(constant_time_equal("abc", "abd"));
  EXPECT_FALSE(constant_time_equal("abc", "abcd"));
  EXPECT_FALSE(constant_time_equal("", "a"));
  EXPECT_TRUE(constant_time_equal("", ""));
}

TEST(Access, TokenListsFromTheEnvironment) {
  EXPECT_EQ(split_tokens(" a, b ,,c "), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_TRUE(split_tokens("").empty());
}

}  // namespace
}  // namespace colonflat::server
