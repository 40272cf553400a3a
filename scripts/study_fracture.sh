#!/usr/bin/env bash
# Fracture validation study (issue 9): mode-I Griffith plate (failure stress vs LEFM with the
# finite-width factor) and Sneddon's pressurised crack (mid-crack opening), δ-convergence at fixed
# m over three resolutions. Writes docs/fracture-*.csv and docs/fracture-*.png.
#   scripts/study_fracture.sh [build-dir]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-$ROOT/build}"
BIN="$BUILD/bin/fracture_study"
[ -x "$BIN" ] || cmake --build "$BUILD" -j2 --target fracture_study
cd "$ROOT"
rm -f docs/fracture-griffith.csv docs/fracture-sneddon.csv docs/fracture-sneddon-profile.csv
# Griffith: centre crack a/b = 1/3, h/b = 2, plane stress, E = 72 GPa, G0 = 3.8 J/m²; m = 4 and m = 3.
"$BIN" griffith --m 4 --cells 8 16 32 --csv docs/fracture-griffith.csv
"$BIN" griffith --m 3 --cells 8 16 32 --csv docs/fracture-griffith.csv
# Sneddon: a/b = 1/7, h/b = 1, p = 1 MPa, m = 3 (the profile of the finest run) and m = 4.
"$BIN" sneddon --m 3 --cells 8 16 24 --csv docs/fracture-sneddon.csv --profile docs/fracture-sneddon-profile.csv
"$BIN" sneddon --m 4 --cells 8 16 24 --csv docs/fracture-sneddon.csv
/usr/bin/python3 scripts/study_fracture.py
