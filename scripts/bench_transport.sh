#!/usr/bin/env bash
# Runs bench_transport and prints the markdown table of docs/bench-transport.md.
#   scripts/bench_transport.sh [build dir]
set -euo pipefail
BUILD="${1:-$(cd "$(dirname "$0")/.." && pwd)/build}"
out=$(mktemp /tmp/bench_transport.XXXXXX.json)
"$BUILD/bin/bench_transport" --benchmark_out="$out" --benchmark_out_format=json >&2
/usr/bin/python3 - "$out" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
rows = {}
for b in d["benchmarks"]:
    kind, tr = b["name"].split("/")[0], b["name"].split("/")[1]
    n = int(b["points"])
    rows.setdefault((tr, n), {})[kind] = (b["real_time"], b["GB/s"])
print(f"load average at start: {d['context'].get('load_avg')}\n")
print("| transport | points | raw relay µs/window | coupler µs/window | coupler / raw | raw GB/s | coupler GB/s | coupler bandwidth / raw |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for (tr, n), r in sorted(rows.items()):
    if "raw_relay" not in r or "coupler" not in r: continue
    (rt, rg), (ct, cg) = r["raw_relay"], r["coupler"]
    print(f"| {tr} | {n:,} | {rt:,.0f} | {ct:,.0f} | {ct/rt:.2f} | {rg:.3f} | {cg:.3f} | {cg/rg:.0%} |")
PY
