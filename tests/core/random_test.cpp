#include "fge/core/random.h"

#include <cmath>

#include <gtest/gtest.h>

namespace fge {

TEST(CounterRng, Is_a_pure_function_of_key_and_counter) {
  CounterRng a(derive_key(42, 7));
  CounterRng b(derive_key(42, 7));
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.next_u64(), b.next_u64());
  CounterRng jumped(derive_key(42, 7), 50);
  CounterRng walked(derive_key(42, 7));
  for (int i = 0; i < 50; ++i) walked.next_u64();
  EXPECT_EQ(jumped.next_u64(), walked.next_u64());
  EXPECT_NE(derive_key(42, 7), derive_key(42, 8));
  EXPECT_NE(derive_key(42, 7), derive_key(43, 7));
}

TEST(CounterRng, Normal_has_unit_moments) {
  CounterRng r(derive_key(1, 2));
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double v = r.normal();
    sum += v;
    sum2 += v * v;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.02);
  for (int i = 0; i < 1000; ++i) {
    const double u = r.uniform();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    EXPECT_LT(r.below(10), 10u);
  }
}

}  // namespace fge
