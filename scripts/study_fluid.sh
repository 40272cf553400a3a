#!/usr/bin/env bash
# Build fsi-fluid and run the fluid speed-against-error study (docs/fluid-study.md, .png).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cmake -S "$ROOT" -B "$ROOT/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$ROOT/build" -j "${FSI_JOBS:-2}" --target fsi-fluid
exec /usr/bin/python3 "$ROOT/scripts/study_fluid.py" "$@"
