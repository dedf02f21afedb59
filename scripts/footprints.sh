#!/usr/bin/env bash
# Footprints of a device build (scripts/cross.sh's build-<target>, or a native build): the
# static core libraries' size, the C API example's stripped size as built (comac linked
# statically, the C and C++ runtimes, OpenMP and libpng dynamically) and linked fully static
# (-static: one file to copy to a board), and the example's peak resident memory over FRAMES
# frames of the embedded preset's checkpoint (sensor frames of POINTS points, a 240 x 151 image):
# the adapter alone (the example's `sync` run) and with its three frames in the asynchronous
# mode after them (which holds three predicting copies of the method besides the adapter).
# Under qemu-user the peak is qemu's own resident set, which holds the guest's pages plus the
# emulator's (its translator and code cache): an upper bound on the board's.
#
#   scripts/footprints.sh BUILD_DIR [FRAMES [POINTS]]      prints one JSON object
set -euo pipefail
cd "$(dirname "$0")/.."
build=$1 frames=${2:-100} points=${3:-12000}
ckpt=checkpoints/embedded/source.ckpt
cache() { sed -n "s/^$1:[A-Z]*=//p" "$build/CMakeCache.txt"; }
strip=$(cache CMAKE_STRIP)  # the target's (aarch64-linux-gnu-strip, ...)
cxx=$(cache CMAKE_CXX_COMPILER)  # not cached in a cross build: the toolchain file names it
[ -n "$cxx" ] || cxx=$(dirname "$strip")/$(basename "$strip" | sed 's/strip$/g++/')
# The emulator of a cross build, as the toolchain files set it (cmake/toolchains/debian-multiarch.cmake).
triple=$(basename "$cxx"); triple=${triple%-g++}
case "$triple" in
  aarch64-linux-gnu) emulator="qemu-aarch64 -L /usr/$triple -E LD_LIBRARY_PATH=/usr/$triple/lib" ;;
  arm-linux-gnueabihf) emulator="qemu-arm -L /usr/$triple -E LD_LIBRARY_PATH=/usr/$triple/lib" ;;
  *) emulator="" ;;
esac
cmake --build "$build" --target capi_example >/dev/null

libs=(tensor/libcomac_tensor.a kernels/libcomac_kernels.a sparse_conv/libcomac_sparse_conv.a
      autograd/libcomac_autograd.a comac/libcomac_core.a comac/libcomac_capi.a)
core_bytes=0
for l in "${libs[@]}"; do core_bytes=$(( core_bytes + $(stat -c %s "$build/$l") )); done

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$strip" -o "$tmp/dynamic" "$build/bin/capi_example"
# The same link line with -static, for the one-file binary.
# Shared libraries named by path (libpng, zlib, libgomp) become their static archives.
link=$(cd "$build" && ninja -t commands capi_example | tail -n 1 | sed -E 's#/lib(png|png16|z|gomp)\.so( |$)#/lib\1.a\2#g')
(cd "$build" && eval "${link/ -o bin\/capi_example / -static -o $tmp/static }") 2>"$tmp/static.log" ||
  { echo "footprints: the static link failed:" >&2; cat "$tmp/static.log" >&2; exit 1; }
"$strip" "$tmp/static"

# Peak RSS: GNU time's maximum resident set of the process (qemu's, under emulation).
peak() {  # peak() OUT [sync]: runs the example, its maximum resident KiB into OUT
  /usr/bin/time -f '%M' -o "$1" env COMAC_THREADS="${COMAC_THREADS:-2}" OMP_WAIT_POLICY=PASSIVE $emulator \
    "$tmp/static" "$ckpt" "$frames" "$points" ${2:-} >"$tmp/run.log" ||
    { echo "footprints: the example failed:" >&2; cat "$tmp/run.log" >&2; exit 1; }
}
peak "$tmp/rss_async"
peak "$tmp/rss" sync
in_view=$(sed -n 's/^\([0-9]*\) of .* points in view$/\1/p' "$tmp/run.log")
printf '{"build": "%s", "arch": "%s", "compiler": "%s", "core_static_libs_bytes": %d, "example_stripped_bytes": %d, "example_static_stripped_bytes": %d, "frames": %d, "points": %d, "points_in_view": %s, "threads": %s, "peak_rss_kib": %d, "peak_rss_with_async_kib": %d, "emulated": %s}\n' \
  "$build" "$(cache COMAC_MARCH)" "$("$cxx" -dumpfullversion) $(basename "$cxx")" "$core_bytes" "$(stat -c %s "$tmp/dynamic")" \
  "$(stat -c %s "$tmp/static")" "$frames" "$points" "${in_view:-null}" "${COMAC_THREADS:-2}" "$(cat "$tmp/rss")" "$(cat "$tmp/rss_async")" \
  "$([ -n "$emulator" ] && echo true || echo false)"
