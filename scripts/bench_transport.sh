#!/usr/bin/env bash
# Transport benchmark (issue 2): builds bench_transport, runs it REPS times, and prints the table of
# docs/bench-transport.md with the issue's targets judged per row. Each repetition runs every size
# for the raw ZeroMQ relay and the coupler side by side; a row's figure is, for both alike, the
# best (lowest) over the repetitions of the median round trip per window. The load average
# (`uptime`) before and after each repetition is printed with the table.
#
#   scripts/bench_transport.sh                  # 3 repetitions, table on stdout
#   scripts/bench_transport.sh --reps 5 --write-doc   # also replace the table in docs/bench-transport.md
#   options: --reps N, --build DIR (default: build), --no-build, --write-doc,
#            --default-malloc (glibc defaults instead of fsi::transport::retain_freed_memory()),
#            --filter REGEX (benchmark filter, e.g. '/1000000/')
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="$ROOT/build"
REPS=3
WRITE_DOC=0
BUILD_IT=1
EXTRA=()
FILTER=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --reps) REPS="$2"; shift 2 ;;
    --build) BUILD="$(cd "$2" && pwd)"; shift 2 ;;
    --no-build) BUILD_IT=0; shift ;;
    --write-doc) WRITE_DOC=1; shift ;;
    --default-malloc) EXTRA+=(--default-malloc); shift ;;
    --filter) FILTER="$2"; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "bench_transport.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if [[ $BUILD_IT == 1 ]]; then
  [[ -f "$BUILD/CMakeCache.txt" ]] || cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >&2
  cmake --build "$BUILD" --target bench_transport -j2 >&2
fi
BIN="$BUILD/bin/bench_transport"
[[ -x "$BIN" ]] || { echo "bench_transport.sh: $BIN not found (build the bench_transport target)" >&2; exit 2; }
work=$(mktemp -d /tmp/bench_transport.XXXXXX)
trap 'rm -rf "$work"' EXIT
for ((r = 1; r <= REPS; ++r)); do
  echo "repetition $r/$REPS: $(uptime)" >&2
  uptime > "$work/load_before_$r"
  args=(--benchmark_out="$work/rep_$r.json" --benchmark_out_format=json "${EXTRA[@]}")
  [[ -n "$FILTER" ]] && args+=(--benchmark_filter="$FILTER")
  "$BIN" "${args[@]}" >&2
  uptime > "$work/load_after_$r"
done
table=$(/usr/bin/python3 - "$work" "$REPS" "${EXTRA[*]:-}" <<'PY'
import glob, json, os, sys
work, reps, extra = sys.argv[1], int(sys.argv[2]), sys.argv[3]
rows, ctx = {}, None
for r in range(1, reps + 1):
    d = json.load(open(os.path.join(work, f"rep_{r}.json")))
    ctx = ctx or d["context"]
    for b in d["benchmarks"]:
        kind, tr = b["name"].split("/")[:2]
        n = int(b["points"])
        e = rows.setdefault((tr, n), {}).setdefault(kind, {"median": [], "faults": []})
        e["median"].append(b["median_us"])
        e["faults"].append(b["faults_per_window"])
def load(path):
    s = open(path).read().strip()
    return s[s.find("load average"):] if "load average" in s else s
print(f"`scripts/bench_transport.sh --reps {reps}{' ' + extra if extra else ''}` — {ctx['date']}, "
      f"{ctx['num_cpus']} CPUs at {ctx['mhz_per_cpu']} MHz, host {ctx['host_name']}; "
      f"figures: best of {reps} repetitions of the median round trip per window, raw relay and coupler alike; "
      f"the paired column compares raw relay and coupler within each repetition, and its median gives the verdict.")
print()
for r in range(1, reps + 1):
    print(f"- repetition {r}: before {load(os.path.join(work, f'load_before_{r}'))}; "
          f"after {load(os.path.join(work, f'load_after_{r}'))}")
print()
print("| transport | points | raw relay µs/window | coupler µs/window | coupler / raw | raw GB/s | coupler GB/s | "
      "coupler bandwidth / raw | paired: median (range) of the repetitions' bandwidth ratios | "
      "page faults per window (raw / coupler) | target | verdict |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- |")
verdicts = []
for (tr, n), r in sorted(rows.items()):
    if "raw_relay" not in r or "coupler" not in r:
        continue
    rt, ct = min(r["raw_relay"]["median"]), min(r["coupler"]["median"])
    rf, cf = min(r["raw_relay"]["faults"]), min(r["coupler"]["faults"])
    rg, cg = 96 * n / (rt * 1e3), 96 * n / (ct * 1e3)  # bytes per window / µs -> GB/s
    # paired: raw relay and coupler of the same repetition ran back to back (same machine state);
    # the verdict uses the median of these ratios (the host's drift between repetitions, 15-18 ms
    # for the raw relay at 10^6 points, cancels in each pair), docs/bench-transport.md
    pr = sorted(a / b for a, b in zip(r["raw_relay"]["median"], r["coupler"]["median"]))
    pm = pr[len(pr) // 2] if len(pr) % 2 else 0.5 * (pr[len(pr) // 2 - 1] + pr[len(pr) // 2])
    paired = f"{pm:.0%} ({pr[0]:.0%}–{pr[-1]:.0%})"
    if n in (100, 1000):
        target, ok = "coupler ≤ 1.25 × raw (paired median)", pm >= 1 / 1.25
    elif n == 1000000:
        target, ok = "bandwidth ≥ 70 % of raw (paired median)", pm >= 0.70
    else:
        target, ok = "—", None
    verdict = "—" if ok is None else ("**met**" if ok else "**missed**")
    if ok is not None:
        verdicts.append(ok)
    print(f"| {tr} | {n:,} | {rt:,.0f} | {ct:,.0f} | {ct / rt:.2f} | {rg:.3f} | {cg:.3f} | {cg / rg:.0%} | {paired} | "
          f"{rf:,.1f} / {cf:,.1f} | {target} | {verdict} |")
print()
print(f"Targets met: {sum(verdicts)} of {len(verdicts)} rows.")
PY
)
echo "$table"
if [[ $WRITE_DOC == 1 ]]; then
  doc="$ROOT/docs/bench-transport.md"
  /usr/bin/python3 - "$doc" "$table" <<'PY'
import sys
doc, table = sys.argv[1], sys.argv[2]
s = open(doc).read()
b, e = "<!-- bench-table:begin -->", "<!-- bench-table:end -->"
if b not in s or e not in s:
    sys.exit(f"{doc}: markers {b} / {e} not found")
s = s[: s.index(b) + len(b)] + "\n" + table + "\n" + s[s.index(e):]
open(doc, "w").write(s)
print(f"wrote the table into {doc}", file=sys.stderr)
PY
fi
