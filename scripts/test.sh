#!/usr/bin/env bash
# Builds comac and runs every test: the default (-march=native) build in full, with the
# simulator's tests once per Embree ISA this CPU runs and a two-lap soak at two threads (label
# soak-short; the full soak, label soak, is left out), then the main job in a short mode
# (`comac demo --frames 3`: an abort of the main job fails the run); the portable build
# (COMAC_NATIVE=OFF, what a 128-bit-SIMD device gets) on the whole suite but the soak; the
# libFuzzer targets for a bounded time (clang, COMAC_FUZZ); then the suite once more under
# AddressSanitizer + UndefinedBehaviorSanitizer (COMAC_SANITIZE); between the last two, the ARM
# cross builds' core suites under qemu-user when the run is within its budget. Exit code is non-zero on any
# failure; each phase prints its time.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
jobs=${COMAC_BUILD_JOBS:-2}
# ccache keys on paths relative to the checkout, so a fresh clone elsewhere reuses the cache.
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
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
(cd build && COMAC_THREADS=1 ctest --output-on-failure -j"$jobs" -LE '^soak$')
phase_done

phase "main job, short (comac demo --frames 3, the committed checkpoint, native build)"
build/bin/comac demo --frames 3
phase_done

# The per-ISA Embree runs are left to the native phase: Embree picks its kernels at run time,
# whatever -march comac was built with.
phase "portable build (COMAC_NATIVE=OFF): all tests but soak and the Slurm cluster (once is enough: native)"
cmake -S . -B build-portable -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOMAC_NATIVE=OFF -DCOMAC_TEST_SCOPE=all -DCOMAC_BUILD_BENCH=OFF >/dev/null
cmake --build build-portable -j"$jobs"
(cd build-portable && COMAC_THREADS=1 ctest --output-on-failure -j"$jobs" -LE 'soak|embree|slurm')
phase_done

phase "fuzz build (clang, COMAC_FUZZ=ON): each fuzzer over its corpus, then ${fuzz_seconds} s of fresh fuzzing"
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
      -DCOMAC_FUZZ=ON -DCOMAC_BUILD_TESTS=OFF -DCOMAC_BUILD_BENCH=OFF >/dev/null
fuzz_targets=()
for src in fuzz/fuzz_*.cpp; do fuzz_targets+=("$(basename "$src" .cpp)"); done
cmake --build build-fuzz -j"$jobs" --target "${fuzz_targets[@]}"
./scripts/fuzz.sh "$fuzz_seconds" build-fuzz
phase_done

# ARM devices under qemu-user (scripts/cross.sh: Debian's cross toolchains and multiarch
# packages, the device build without the simulator and LAME): aarch64's core suites and armhf's
# kernels and C API, each at one thread and the threaded tests at two, then the embedded
# checkpoint's state and predictions recorded on x86-64 checked on the target and the target's
# back here. Emulated time is no measurement. Budget: the two phases took 28 + 21 minutes on 2
# cores here (armhf from a cold cache, both beside another job), and with the x86-64 phases compiled
# from a cold cache (a change to a header everything
# includes: about 50 minutes) the run would pass 90, so they run only when the run has used less
# than COMAC_CI_ARM_BUDGET_S (1200 s) so far (a warm cache: about 17 minutes), and say so when not.
arm_budget=${COMAC_CI_ARM_BUDGET_S:-1200}
if (( SECONDS - t0 < arm_budget )); then
  phase "aarch64 cross build under qemu-aarch64: tensor, kernels, sparse_conv, autograd, comac, capi"
  COMAC_BUILD_JOBS=$jobs COMAC_CROSS_TWO_THREADS=threaded COMAC_NATIVE_BUILD=build \
    ./scripts/cross.sh aarch64 tensor,kernels,sparse_conv,autograd,comac,capi
  phase_done
  phase "armhf cross build under qemu-arm: kernels, capi"
  COMAC_BUILD_JOBS=$jobs COMAC_CROSS_TWO_THREADS=threaded COMAC_NATIVE_BUILD=build ./scripts/cross.sh armhf kernels,capi
  phase_done
else
  echo "== ARM phases skipped: $(( SECONDS - t0 )) s used so far, over the ${arm_budget} s that leaves room for cold" \
       "cross builds (run them alone: scripts/cross.sh aarch64; scripts/cross.sh armhf)"
fi

# Last, so that ctest's summary closes the log. The install test is left out: its consumer
# project links the instrumented static libraries without the sanitizer runtimes.
phase "sanitizer build (COMAC_SANITIZE=ON: ASan + UBSan, UB aborts): all tests but soak, install, the per-ISA Embree runs and the Slurm cluster"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOMAC_SANITIZE=ON -DCOMAC_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j"$jobs"
(cd build-asan && COMAC_THREADS=1 ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1 \
   UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j"$jobs" -LE 'soak|install|embree|slurm')
phase_done
