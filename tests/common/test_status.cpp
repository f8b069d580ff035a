// Status and Result: the one error convention.
#include "fixlag/common/status.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace fixlag {
namespace {

Result<int> parsePositive(const std::string& s) {
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
    return Status::parseError("'" + s + "' is not a whole number");
  return std::stoi(s);
}

TEST(Status, DefaultIsSuccessWithoutMessage) {
  const Status s;
  EXPECT_TRUE(s.ok());
  EXPECT_TRUE(static_cast<bool>(s));
  EXPECT_EQ(s.code(), StatusCode::kOk);
  EXPECT_TRUE(s.message().empty());
}

TEST(Status, FailureKeepsCodeAndMessageAndTakesContext) {
  const Status s = Status::invalidArgument("lag must be > 0; got -1");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  const Status c = s.withContext("SmootherOptions");
  EXPECT_EQ(c.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(c.message(), "SmootherOptions: lag must be > 0; got -1");
  EXPECT_TRUE(Status().withContext("x").message().empty());  // success stays success
  EXPECT_STREQ(toString(StatusCode::kParseError), "parse error");
}

TEST(Result, HoldsAValueOrTheReason) {
  const Result<int> good = parsePositive("42");
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 42);
  EXPECT_TRUE(good.status().ok());
  const Result<int> bad = parsePositive("4x2");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kParseError);
  EXPECT_EQ(bad.status().message(), "'4x2' is not a whole number");
  EXPECT_EQ(bad.valueOr(-1), -1);
  EXPECT_EQ(good.valueOr(-1), 42);
}

TEST(Result, MovesOnlyTypes) {
  Result<std::unique_ptr<int>> r = std::make_unique<int>(7);
  ASSERT_TRUE(r.ok());
  std::unique_ptr<int> p = std::move(r).value();
  EXPECT_EQ(*p, 7);
}

}  // namespace
}  // namespace fixlag
