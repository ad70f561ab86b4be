#!/usr/bin/env bash
# The certified default's cost per task against another build's direct search (issue #12's
# "at most 3x today's direct per task", where "today" is the day the issue was filed: build
# that commit, a35e141, and pass its binary as OLD).
#
#   scripts/cost_against_baseline.sh OLD NEW TASK.toml... > cost.csv
#   scripts/cost_against_baseline.sh --summary cost.csv
#
# Per task, process CPU (perf stat task-clock, RAYON_NUM_THREADS=1, the least of ROUNDS=2 runs,
# old and new alternated) of: OLD `percentile --method direct` (its default, each joint's own
# z), NEW `percentile` (the certified default, each joint's own z), both again with
# `--no-per-joint`, and NEW `percentile --method direct --no-per-joint` (the same-code ratio).
# OLD reads each task through a copy without the fields it does not know (box height, grip
# height, strength_range, ...), dropped one by one as its parser names them. Needs perf and
# python3 (for --summary). A measurement, not a test: CI does not run it.
set -euo pipefail
if [ "${1:-}" = "--summary" ]; then
    python3 - "$2" <<'EOF'
import csv, statistics as st, sys
rows = list(csv.DictReader(open(sys.argv[1])))
pairs = [("new_cert_pj", "old_direct_pj", "default (each joint's own z): NEW certified / OLD direct"),
         ("new_cert_npj", "old_direct_npj", "--no-per-joint: NEW certified / OLD direct"),
         ("new_cert_npj", "new_direct_npj", "--no-per-joint: NEW certified / NEW direct")]
for label, rs in [("study", [r for r in rows if not r["task"].startswith("random")]),
                  ("random", [r for r in rows if r["task"].startswith("random")])]:
    if not rs:
        continue
    for a, b, name in pairs:
        r = sorted(float(x[a]) / float(x[b]) for x in rs)
        tot = sum(float(x[a]) for x in rs) / sum(float(x[b]) for x in rs)
        print(f"{label:7s} {name:58s} median {st.median(r):.2f}x  p90 {r[int(0.9 * len(r))]:.2f}x"
              f"  max {r[-1]:.2f}x  total {tot:.2f}x  above 3x: {sum(v > 3 for v in r)}/{len(r)}")
    print(label, "median CPU ms:", {k: round(st.median(float(x[k]) for x in rs), 1) for k in
          ["old_direct_pj", "new_cert_pj", "old_direct_npj", "new_cert_npj", "new_direct_npj"]})
EOF
    exit 0
fi
OLD=$1 NEW=$2
shift 2
export RAYON_NUM_THREADS=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cpu() { perf stat -x, -e task-clock "$@" 2>&1 >/dev/null | grep task-clock | cut -d, -f1 || true; }
z() { "$@" 2>/dev/null | grep -o 'z = -\?[0-9.]*' | head -1 | cut -d' ' -f3 || true; }
old_copy() {
    local dst="$work/$(basename "$1")" out line
    cp "$1" "$dst"
    for _ in $(seq 1 20); do
        out=$("$OLD" niosh "$dst" 2>&1 || true)
        echo "$out" | grep -q 'unknown field' || break
        line=$(echo "$out" | grep -o 'error at line [0-9]*' | grep -o '[0-9]*$')
        sed -i "${line}d" "$dst"
    done
    echo "$dst"
}
echo "task,old_direct_pj,new_cert_pj,old_direct_npj,new_cert_npj,new_direct_npj,z_old,z_new"
for f in "$@"; do
    o=$(old_copy "$f")
    best=(1e9 1e9 1e9 1e9 1e9)
    for _ in $(seq 1 "${ROUNDS:-2}"); do
        v=("$(cpu "$OLD" percentile --method direct "$o")" "$(cpu "$NEW" percentile "$f")"
            "$(cpu "$OLD" percentile --method direct --no-per-joint "$o")"
            "$(cpu "$NEW" percentile --no-per-joint "$f")"
            "$(cpu "$NEW" percentile --method direct --no-per-joint "$f")")
        for i in 0 1 2 3 4; do
            best[i]=$(python3 -c "print(min(${best[i]}, ${v[i]:-1e9}))")
        done
    done
    echo "$(basename "$f" .toml),${best[0]},${best[1]},${best[2]},${best[3]},${best[4]},$(z "$OLD" percentile --method direct --no-per-joint "$o"),$(z "$NEW" percentile --no-per-joint "$f")"
done
