#!/usr/bin/env bash
# Cross-builds comac's device build for a 64-bit or 32-bit ARM Linux target with Debian's own
# toolchains and multiarch packages, and runs its tests under qemu-user (plain ctest: the
# toolchain file sets CMAKE_CROSSCOMPILING_EMULATOR), once at one thread and once at two.
#
#   scripts/cross.sh aarch64|armhf [all|SUITES]
#   scripts/cross.sh riscv64 [tensor,kernels]
#
# SUITES: which suites to build and run, comma-separated, of tensor, kernels, sparse_conv,
# autograd, comac (the methods on generated frames and the C API's gtests) and capi (the C API
# example and the portability check of the checkpoint and state recorded on x86-64); `all`
# (the default) is every one. COMAC_MARCH (environment) names the board's CPU or architecture
# (e.g. cortex-a72, armv8.2-a; armv7-a+neon-vfpv4), COMAC_BUILD_JOBS the parallel compiles (2).
# COMAC_NATIVE_BUILD: an x86-64 build directory whose capi_predictions then checks this
# target's state and predictions, the way back. Installs what is missing (apt, idempotent:
# nothing is asked of apt on a machine that has it all). Release, without the simulator or
# LAME (COMAC_WITH_SIM=OFF, COMAC_WITH_LAME=OFF), no benchmarks; build-<target>/ in the checkout.
# riscv64: Debian 12 has no riscv64 packages to link the layers above the kernels against (no
# libpng:riscv64), so its build is the tensor and kernels layers and suites only
# (COMAC_TEST_SCOPE=kernels), with GoogleTest cross-built here from the host's sources.
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:-}
suites=${2:-all}
case "$target" in
  aarch64) deb=arm64 triple=aarch64-linux-gnu qemu=qemu-aarch64 ;;
  armhf) deb=armhf triple=arm-linux-gnueabihf qemu=qemu-arm ;;
  riscv64) deb="" triple=riscv64-linux-gnu qemu=qemu-riscv64 ;;
  *) echo "usage: scripts/cross.sh aarch64|armhf [all|tensor,kernels,sparse_conv,autograd,comac,capi]" >&2
     echo "       scripts/cross.sh riscv64 [tensor,kernels]" >&2; exit 2 ;;
esac
if [ -z "$deb" ]; then
  [ "$suites" = all ] && suites=tensor,kernels
  IFS=, read -ra asked <<<"$suites"
  for s in "${asked[@]}"; do
    [ "$s" = tensor ] || [ "$s" = kernels ] ||
      { echo "cross: $target builds the tensor and kernels suites only (no $target packages to link '$s' against)" >&2; exit 2; }
  done
fi
[ "$suites" = all ] && suites=tensor,kernels,sparse_conv,autograd,comac,capi
jobs=${COMAC_BUILD_JOBS:-2}
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1

# ---- what is missing, from apt ------------------------------------------------------------
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
if [ -n "$deb" ] && ! dpkg --print-foreign-architectures | grep -qx "$deb"; then
  echo "cross: adding the $deb architecture to dpkg"
  $SUDO dpkg --add-architecture "$deb"
fi
if [ -n "$deb" ]; then
  pkgs=(cmake ninja-build ccache libeigen3-dev qemu-user "crossbuild-essential-$deb"
        "libpng-dev:$deb" "zlib1g-dev:$deb" "libgtest-dev:$deb")
else  # no multiarch packages: the cross compiler, and GoogleTest's sources to build it with
  pkgs=(cmake ninja-build ccache libeigen3-dev qemu-user "g++-$triple" libgtest-dev)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "cross: installing ${missing[*]}"
  # Another apt may hold the lock (a parallel installer): wait for it rather than fail.
  $SUDO apt-get -o DPkg::Lock::Timeout=600 update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}"
fi

# ---- configure and build --------------------------------------------------------------------
build=build-$target
extra=()
if [ -z "$deb" ]; then  # GoogleTest for the target, from the host's sources, once
  gtest=$PWD/$build/googletest
  if [ ! -f "$gtest/lib/cmake/GTest/GTestConfig.cmake" ]; then
    cmake -S /usr/src/googletest -B "$build/googletest-build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
          -DCMAKE_TOOLCHAIN_FILE="$PWD/cmake/toolchains/$triple.cmake" -DBUILD_GMOCK=OFF \
          -DCMAKE_INSTALL_PREFIX="$gtest" >/dev/null
    cmake --build "$build/googletest-build" -j"$jobs" --target install >/dev/null
  fi
  extra=(-DCOMAC_TEST_SCOPE=kernels -DGTest_DIR="$gtest/lib/cmake/GTest")
fi
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_TOOLCHAIN_FILE="cmake/toolchains/$triple.cmake" -DCOMAC_NATIVE=OFF -DCOMAC_MARCH="${COMAC_MARCH:-}" \
      -DCOMAC_WITH_SIM=OFF -DCOMAC_WITH_LAME=OFF -DCOMAC_BUILD_BENCH=OFF "${extra[@]}" >/dev/null
targets=() labels=()
IFS=, read -ra wanted <<<"$suites"
for s in "${wanted[@]}"; do
  case "$s" in
    tensor|kernels|sparse_conv|autograd|comac) targets+=("test_$s") labels+=("$s") ;;
    capi) targets+=(capi_example capi_predictions) labels+=(capi) ;;
    *) echo "cross: unknown suite '$s'" >&2; exit 2 ;;
  esac
done
cmake --build "$build" -j"$jobs" --target "${targets[@]}"
label_re=$(IFS='|'; echo "^(${labels[*]})\$")

# ---- the tests under qemu, at one thread and at two ------------------------------------------
# At one thread two tests run at a time (one per core); at two threads one at a time.
# COMAC_CROSS_TWO_THREADS=threaded (the CI's budget) runs at two threads only the tests whose
# names say they compare thread counts or run threads (they also check 1 against 2 threads in
# the one-thread pass); `all` (the default) runs every test again at two threads.
echo "cross: $target ($("$qemu" --version | head -n1)), suites ${suites}"
(cd "$build" && COMAC_THREADS=1 ctest --output-on-failure --timeout 3000 -j"$jobs" -L "$label_re")
two=()
[ "${COMAC_CROSS_TWO_THREADS:-all}" = threaded ] && two=(-R '[Tt]hread|Async|Capi|Portable')
(cd "$build" && COMAC_THREADS=2 ctest --output-on-failure --timeout 3000 -j1 -L "$label_re" "${two[@]}")

# ---- a state written on x86-64 here, loaded on the target, and the target's loaded back -----
# tests/portable/x86_64 holds recorded predictions but not the 13 MB state: with an x86-64 build
# at hand, record both afresh, check them on the target, then check the target's on x86-64.
if [ -n "${COMAC_NATIVE_BUILD:-}" ] && [[ ",$suites," == *,capi,* ]]; then
  ckpt=checkpoints/embedded/source.ckpt
  emulator=(env OMP_WAIT_POLICY=PASSIVE "$qemu" -L "/usr/$triple" -E "LD_LIBRARY_PATH=/usr/$triple/lib")
  rm -rf "$build/from-x86" "$build/to-x86" "$build/back-on-x86"
  mkdir -p "$build/from-x86" "$build/to-x86" "$build/back-on-x86"
  echo "cross: x86-64 -> $target: a state and predictions recorded by $COMAC_NATIVE_BUILD"
  "$COMAC_NATIVE_BUILD/bin/capi_predictions" record "$ckpt" "$build/from-x86"
  "${emulator[@]}" "$build/bin/capi_predictions" check "$ckpt" "$build/from-x86" "$build/to-x86"
  echo "cross: $target -> x86-64: the target's state and predictions on x86-64"
  "$COMAC_NATIVE_BUILD/bin/capi_predictions" check "$ckpt" "$build/to-x86" "$build/back-on-x86"
fi
