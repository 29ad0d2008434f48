// VIDA_RETURN_IF_ERROR in a function that returns a Status and in one that returns an
// Expected<T>, with a Status and an Expected<T> as its argument: an error leaves the enclosing
// function with its message and code; success goes on, and the argument is evaluated once.
#include "engine/common/expected.h"

#include <gtest/gtest.h>

namespace vida {
namespace {

Status Fails(ErrorCode code) { return Error{"it failed", code}; }
Expected<int> Gives(int v) { return v; }
Expected<int> Refuses() { return Error{"no value", ErrorCode::kBadInput}; }

// Returns a Status: runs `first`, then counts how far it got in `*reached`.
template <typename F>
Status InStatus(F first, int* reached) {
  VIDA_RETURN_IF_ERROR(first());
  *reached = 1;
  return Status::Ok();
}

template <typename F>
Expected<double> InExpected(F first, int* reached) {
  VIDA_RETURN_IF_ERROR(first());
  *reached = 1;
  return 2.5;
}

TEST(ReturnIfError, StatusErrorLeavesAStatusFunctionWithItsMessageAndCode) {
  int reached = 0;
  const Status s = InStatus([] { return Fails(ErrorCode::kMalformedMessage); }, &reached);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error(), "it failed");
  EXPECT_EQ(s.code(), ErrorCode::kMalformedMessage);
  EXPECT_EQ(reached, 0);
}

TEST(ReturnIfError, ExpectedErrorLeavesAStatusFunction) {
  int reached = 0;
  const Status s = InStatus(Refuses, &reached);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error(), "no value");
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_EQ(reached, 0);
}

TEST(ReturnIfError, ErrorsLeaveAnExpectedFunction) {
  int reached = 0;
  const Expected<double> a =
      InExpected([] { return Fails(ErrorCode::kProtocolVersion); }, &reached);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.error(), "it failed");
  EXPECT_EQ(a.code(), ErrorCode::kProtocolVersion);
  const Expected<double> b = InExpected(Refuses, &reached);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.code(), ErrorCode::kBadInput);
  EXPECT_EQ(reached, 0);
}

TEST(ReturnIfError, SuccessGoesOnAndEvaluatesTheArgumentOnce) {
  int calls = 0, reached = 0;
  const Status s = InStatus(
      [&] {
        ++calls;
        return Status::Ok();
      },
      &reached);
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(reached, 1);
  EXPECT_EQ(calls, 1);
  reached = 0;
  const Expected<double> e = InExpected(
      [&] {
        ++calls;
        return Gives(7);
      },
      &reached);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(*e, 2.5);
  EXPECT_EQ(reached, 1);
  EXPECT_EQ(calls, 2);
}

}  // namespace
}  // namespace vida
