// The main of every test binary: passive OpenMP waiting (see tensor/threads.h), then GoogleTest.
#include <gtest/gtest.h>

#include "tensor/threads.h"

int main(int argc, char** argv) {
  comac::ensure_passive_wait_policy(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
