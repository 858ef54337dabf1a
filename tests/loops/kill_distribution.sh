#!/usr/bin/env bash
# How long a lockstep run takes to end after `kill -9` of one node process, N times per
# victim: min / median / p99 / max [ms]. A measurement, run by hand (not in CI):
#
#     bash tests/loops/kill_distribution.sh [N] [victims...]
#
# Uses target/release/railcosim and launch/quarter-bump.toml; each run is a fresh launch.
set -uo pipefail
cd "$(dirname "$0")/../.."
bin=target/release/railcosim
n=${1:-100}
shift || true
victims=("${@:-plant track damper}")
# shellcheck disable=SC2206
victims=(${victims[*]})
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

now_ms() { date +%s%3N; }

for victim in "${victims[@]}"; do
    : >"$scratch/$victim.ms"
    for i in $(seq 1 "$n"); do
        out="$scratch/run-$victim-$i"
        "$bin" launch launch/quarter-bump.toml --quiet --out "$out" \
            --set run.duration=600 >"$scratch/launch.log" 2>&1 &
        launcher=$!
        # Stepping: the recorder has flushed a block.
        until [ -s "$out/pids.json" ] && [ "$(stat -c %s "$out/timeseries.csv" 2>/dev/null || echo 0)" -ge 10000 ]; do
            sleep 0.02
        done
        pid=$(python3 -c "import json,sys; print(json.load(open('$out/pids.json'))['$victim'])")
        t0=$(now_ms)
        kill -9 "$pid"
        wait "$launcher"
        t1=$(now_ms)
        grep -q "node '$victim'" "$scratch/launch.log" || echo "run $i: error does not name $victim" >&2
        echo $((t1 - t0)) >>"$scratch/$victim.ms"
        rm -rf "$out"
    done
    sort -n "$scratch/$victim.ms" | awk -v v="$victim" '
        { a[NR] = $1 }
        END {
            p99 = a[int(0.99 * NR + 0.999)]; if (p99 == "") p99 = a[NR]
            printf "%-8s n=%d  min %d ms  median %d ms  p99 %d ms  max %d ms\n", v, NR, a[1], a[int((NR + 1) / 2)], p99, a[NR]
        }'
done
