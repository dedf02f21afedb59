#include <gtest/gtest.h>

#include "kernels/concat.h"
#include "tensor/tensor.h"
#include "tests/kernels/thread_counts.h"
#include "tests/support/test_support.h"

using namespace comac;
using namespace comac::kernels;

// Sizes around the 16384-float task chunk, rows and NCHW-like planes, empty parts.
TEST(Concat, FastMatchesReferenceAndSplitsBack) {
  Rng rng(1);
  struct Case {
    int64_t outer, na, nb;
  };
  for (Case c : {Case{1, 1, 1}, Case{3, 0, 5}, Case{3, 5, 0}, Case{7, 3, 4}, Case{1, 16383, 1}, Case{1, 16384, 16385},
                 Case{2, 64 * 17 * 31, 32 * 17 * 31}, Case{20001, 16, 16}}) {
    Tensor a = test::random_tensor({c.outer * c.na}, rng), b = test::random_tensor({c.outer * c.nb}, rng);
    const int64_t n = c.outer * (c.na + c.nb);
    Tensor y = Tensor::full({n}, NAN), yr = Tensor::empty({n});  // NaN sentinel: every output is written
    concat_forward(y.data(), a.data(), b.data(), c.outer, c.na, c.nb);
    concat_forward_reference(yr.data(), a.data(), b.data(), c.outer, c.na, c.nb);
    ASSERT_TRUE(test::bitwise_equal(y, yr)) << c.outer << " " << c.na << " " << c.nb;
    Tensor dy = test::random_tensor({n}, rng);
    Tensor da = test::random_tensor(a.shape(), rng), dar = da.clone(), db = test::random_tensor(b.shape(), rng),
           dbr = db.clone();
    concat_backward(da.data(), db.data(), dy.data(), c.outer, c.na, c.nb);
    concat_backward_reference(dar.data(), dbr.data(), dy.data(), c.outer, c.na, c.nb);
    ASSERT_TRUE(test::bitwise_equal(da, dar));
    ASSERT_TRUE(test::bitwise_equal(db, dbr));
    Tensor db2 = test::random_tensor(b.shape(), rng), db2r = db2.clone();  // one side without gradient
    concat_backward(nullptr, db2.data(), dy.data(), c.outer, c.na, c.nb);
    concat_backward_reference(nullptr, db2r.data(), dy.data(), c.outer, c.na, c.nb);
    ASSERT_TRUE(test::bitwise_equal(db2, db2r));
  }
}

TEST(Concat, HandComputedRows) {
  float a[4] = {1, 2, 3, 4}, b[2] = {9, 8}, y[6];
  concat_forward(y, a, b, 2, 2, 1);  // [[1, 2], [3, 4]] + [[9], [8]]
  const float want[6] = {1, 2, 9, 3, 4, 8};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(y[i], want[i]);
}
