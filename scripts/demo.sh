#!/usr/bin/env bash
# Installs what is missing, builds the comac tool and runs its main job on the embedded default.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"${COMAC_BUILD_JOBS:-2}" --target comac_cli
exec build/bin/comac demo "$@"
