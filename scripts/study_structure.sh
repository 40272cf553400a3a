#!/bin/sh
# Build fsi-structure and run the structure study (table + PNG into docs/).
set -e
cd "$(dirname "$0")/.."
cmake --build build -j2 --target fsi-structure
exec /usr/bin/python3 scripts/study_structure.py "$@"
