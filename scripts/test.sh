#!/usr/bin/env bash
# Builds comac and runs every test: the default (-march=native) build in full, then the
# portable build on the tensor and kernel suites. Exit code is non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
jobs=${COMAC_BUILD_JOBS:-2}
# Tests run two at a time (-j2) with one thread each, so the two cores are never oversubscribed;
# the tests that compare thread counts set theirs explicitly.

echo "== native build (COMAC_NATIVE=ON): all tests"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOMAC_NATIVE=ON >/dev/null
cmake --build build -j"$jobs"
(cd build && COMAC_THREADS=1 ctest --output-on-failure -j"$jobs" -LE soak)

echo "== portable build (COMAC_NATIVE=OFF): tensor and kernel tests"
cmake -S . -B build-portable -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOMAC_NATIVE=OFF \
      -DCOMAC_TEST_SCOPE=kernels -DCOMAC_BUILD_BENCH=OFF >/dev/null
cmake --build build-portable -j"$jobs" --target test_tensor test_kernels
(cd build-portable && COMAC_THREADS=1 ctest --output-on-failure -j"$jobs" -L 'tensor|kernels')
