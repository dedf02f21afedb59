#!/usr/bin/env bash
# Builds comac and runs every test: the default (-march=native) build in full, the portable
# build on the tensor and kernel suites, the libFuzzer targets for a bounded time (clang,
# COMAC_FUZZ), then the suite once more under AddressSanitizer + UndefinedBehaviorSanitizer
# (COMAC_SANITIZE). Exit code is non-zero on any failure; each phase prints its time.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
jobs=${COMAC_BUILD_JOBS:-2}
fuzz_seconds=${COMAC_FUZZ_SECONDS:-25}
# Tests run two at a time (-j2) with one thread each, so the two cores are never oversubscribed;
# the tests that compare thread counts set theirs explicitly.
t0=$SECONDS
phase_start=$SECONDS
phase() { echo "== $1"; phase_start=$SECONDS; }
phase_done() { echo "== ($(( SECONDS - phase_start )) s; $(( SECONDS - t0 )) s in all)"; }

phase "native build (COMAC_NATIVE=ON): all tests"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOMAC_NATIVE=ON >/dev/null
cmake --build build -j"$jobs"
(cd build && COMAC_THREADS=1 ctest --output-on-failure -j"$jobs" -LE soak)
phase_done

phase "portable build (COMAC_NATIVE=OFF): tensor and kernel tests"
cmake -S . -B build-portable -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOMAC_NATIVE=OFF \
      -DCOMAC_TEST_SCOPE=kernels -DCOMAC_BUILD_BENCH=OFF >/dev/null
cmake --build build-portable -j"$jobs" --target test_tensor test_kernels
(cd build-portable && COMAC_THREADS=1 ctest --output-on-failure -j"$jobs" -L 'tensor|kernels')
phase_done

phase "fuzz build (clang, COMAC_FUZZ=ON): each fuzzer over its corpus, then ${fuzz_seconds} s of fresh fuzzing"
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
      -DCOMAC_FUZZ=ON -DCOMAC_BUILD_TESTS=OFF -DCOMAC_BUILD_BENCH=OFF >/dev/null
fuzz_targets=()
for src in fuzz/fuzz_*.cpp; do fuzz_targets+=("$(basename "$src" .cpp)"); done
cmake --build build-fuzz -j"$jobs" --target "${fuzz_targets[@]}"
./scripts/fuzz.sh "$fuzz_seconds" build-fuzz
phase_done

# Last, so that ctest's summary closes the log. The install test is left out: its consumer
# project links the instrumented static libraries without the sanitizer runtimes.
phase "sanitizer build (COMAC_SANITIZE=ON: ASan + UBSan, UB aborts): all tests but soak and install"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOMAC_SANITIZE=ON -DCOMAC_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j"$jobs"
(cd build-asan && COMAC_THREADS=1 ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1 \
   UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j"$jobs" -LE 'soak|install')
phase_done
