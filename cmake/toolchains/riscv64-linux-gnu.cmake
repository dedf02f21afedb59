# Cross build for 64-bit RISC-V Linux (RV64GC) with Debian's cross compiler. Debian 12 has no
# riscv64 packages (no multiarch libpng or gtest), so this is a kernels-only build: the tensor
# and kernels layers and their suites (COMAC_TEST_SCOPE=kernels), GoogleTest built from the
# host's sources (/usr/src/googletest, libgtest-dev) with this toolchain:
#   apt-get install g++-riscv64-linux-gnu qemu-user libgtest-dev
#   cmake -S . -B build-riscv64 -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/riscv64-linux-gnu.cmake \
#         -DCOMAC_NATIVE=OFF -DCOMAC_TEST_SCOPE=kernels -DCOMAC_BUILD_BENCH=OFF -DGTest_DIR=...
# (scripts/cross.sh riscv64 does all of it). Tests run through qemu-riscv64.
set(COMAC_TARGET_TRIPLE riscv64-linux-gnu)
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR riscv64)
# The portable baseline when COMAC_MARCH is empty: RV64GC, Debian's riscv64 baseline (scalar
# floating point; GCC 12 does not vectorise for the V extension, rv64gcv).
set(COMAC_TARGET_BASELINE_FLAGS -march=rv64gc)
set(COMAC_TARGET_BASELINE_NAME "rv64gc (portable, scalar)")
set(COMAC_EMULATOR qemu-riscv64)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
