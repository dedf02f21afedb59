// The main of every test binary: passive OpenMP waiting (see tensor/threads.h), then GoogleTest.
// `--comac-env=NAME=VALUE` arguments set environment variables before any test runs: CTest
// passes a registration's settings that way (gtest_discover_tests splits list-valued
// ENVIRONMENT properties, so a second variable cannot ride there).
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "tensor/threads.h"

int main(int argc, char** argv) {
  comac::ensure_passive_wait_policy(argc, argv);
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    const char* prefix = "--comac-env=";
    if (std::strncmp(argv[i], prefix, std::strlen(prefix)) == 0) {
      const std::string kv = argv[i] + std::strlen(prefix);
      const size_t eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) {
        std::fprintf(stderr, "%s: expected --comac-env=NAME=VALUE\n", argv[i]);
        return 2;
      }
      ::setenv(kv.substr(0, eq).c_str(), kv.substr(eq + 1).c_str(), 1);
      continue;
    }
    argv[kept++] = argv[i];
  }
  argc = kept;
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
