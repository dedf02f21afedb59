#!/usr/bin/env bash
# Installs the build into a temporary prefix and builds a small consumer project that does
# find_package(comac) and links comac::comac, then runs it.
set -euo pipefail
build_dir=$1 src_dir=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build_dir" --prefix "$tmp/prefix" >/dev/null
mkdir -p "$tmp/consumer"
cp "$src_dir/CMakeLists.txt.in" "$tmp/consumer/CMakeLists.txt"
cp "$src_dir/consumer.cpp" "$tmp/consumer/"
cmake -S "$tmp/consumer" -B "$tmp/consumer/build" -G Ninja -DCMAKE_PREFIX_PATH="$tmp/prefix" >/dev/null
cmake --build "$tmp/consumer/build" >/dev/null
"$tmp/consumer/build/consumer"
