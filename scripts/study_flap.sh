#!/bin/sh
# Build the FSI executables and run the flap studies in the background-friendly way:
#   nohup scripts/study_flap.sh --resolution coarse > out/study_flap.log 2>&1 &
# Results: docs/flap-study-<resolution>.md/.csv and docs/flap-*-<resolution>.png (study_flap.py).
set -e
cd "$(dirname "$0")/.."
cmake --build build -j2 --target fsi-launch fsi-coupler fsi-fluid fsi-structure
exec /usr/bin/python3 scripts/study_flap.py "$@"
