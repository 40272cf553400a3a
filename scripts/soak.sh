#!/usr/bin/env bash
# Soak test: WINDOWS coupling windows (default 100000) with the analytic dummies at 10^3 points
# through fsi-launch; prints windows/s and each process's resident-memory growth, fails on a
# lost/reordered message (sequence numbers, analytic per-window values) or unbounded growth.
#   scripts/soak.sh [WINDOWS]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${FSI_BUILD_DIR:-$root/build}
cmake --build "$build" -j2 --target test_soak_long > /dev/null
FSI_SOAK_WINDOWS=${1:-100000} "$build/bin/test_soak_long" | grep -E "soak:|OK|FAILED|Failure|error" 
