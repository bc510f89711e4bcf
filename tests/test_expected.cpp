#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "core/expected.hpp"

using namespace mecanum;

namespace {
enum class Why { kEmpty, kTooLong };

Expected<int, Why> parse_digit(const std::string& s) {
  if (s.empty()) return Unexpected{Why::kEmpty};
  if (s.size() > 1) return Unexpected{Why::kTooLong};
  return s[0] - '0';
}
}  // namespace

TEST(Expected, HoldsEitherTheValueOrTheTypedError) {
  const auto seven = parse_digit("7");
  ASSERT_TRUE(seven);
  EXPECT_TRUE(seven.has_value());
  EXPECT_EQ(*seven, 7);
  EXPECT_EQ(seven.value(), 7);
  EXPECT_THROW((void)seven.error(), std::bad_variant_access);

  const auto empty = parse_digit(""), long_ = parse_digit("42");
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error(), Why::kEmpty);
  EXPECT_EQ(long_.error(), Why::kTooLong);
  EXPECT_THROW((void)empty.value(), std::bad_variant_access);
}

TEST(Expected, SameTypeOnBothSidesAndMoveOnlyValues) {
  // The Unexpected wrapper keeps the two sides apart even when they are the same type.
  const Expected<int, int> v = 3, e = Unexpected{3};
  EXPECT_TRUE(v.has_value());
  EXPECT_FALSE(e.has_value());
  EXPECT_EQ(e.error(), 3);

  Expected<std::unique_ptr<int>, Why> p = std::make_unique<int>(5);
  ASSERT_TRUE(p);
  EXPECT_EQ(*p->get(), 5);
  const std::unique_ptr<int> taken = std::move(p).value();
  EXPECT_EQ(*taken, 5);

  const Expected<std::string, Why> s = std::string("abc");
  EXPECT_EQ(s->size(), 3u);
}
