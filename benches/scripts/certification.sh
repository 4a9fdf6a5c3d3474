#!/usr/bin/env bash
# The "Certification" table of BENCHMARKS.md: for each benchmark family, the design
# (`stmpc family`) and its certificate (`stmpc certify`, fast path) as whole processes,
# medians of REPS runs, the checks alone (the certificate's own clock, as `stmpc certify`
# prints it: "checks by the fast path in …"), and with --all the reference
# (`--method lp`) and exact (`--exact`) paths once each. Prints the table's rows
# (markdown) and the load average.
#
#   benches/scripts/certification.sh [--all] [REPS]
#
# Run from the repository root after `cargo build --release --workspace`, with no build
# running. gridm and chain3m are grid.toml and chain3.toml with
# `[family] disturbance_margin = 1e-6`.
set -euo pipefail
all=0
if [[ "${1:-}" == "--all" ]]; then all=1; shift; fi
reps=${1:-5}
bin=target/release/stmpc
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
with_margin() { sed 's/^\[family\]$/[family]\ndisturbance_margin = 1e-6/' "$1" > "$2"; }
with_margin apps/scenarios/grid.toml "$work/gridm.toml"
with_margin apps/scenarios/chain3.toml "$work/chain3m.toml"
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
wall() { /usr/bin/time -f "%e" "$@" 2>&1 >/dev/null | tail -1; }
echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "| family | design | certify \`fast\` | checks | fast / design | \`lp\` (reference) | \`exact\` | exact verdict |"
echo "|---|---|---|---|---|---|---|---|"
for s in apps/scenarios/grid.toml "$work/gridm.toml" apps/scenarios/generator4.toml \
    apps/scenarios/chain3.toml "$work/chain3m.toml" apps/scenarios/vehicle4_coupled.toml; do
    name=$(basename "$s" .toml)
    out="$work/$name"
    design=$(for _ in $(seq "$reps"); do wall "$bin" family --quiet --scenario "$s" --out "$out" || true; done | median)
    fast=$(for _ in $(seq "$reps"); do wall "$bin" certify "$out/family.json" || true; done | median)
    checks=$(for _ in $(seq "$reps"); do "$bin" certify "$out/family.json" 2>/dev/null \
        | awk '/checks by the fast path in/ { print $(NF - 1) }' || true; done | median)
    ratio=$(awk -v f="$fast" -v d="$design" 'BEGIN {printf "%.2f", f / d}')
    lp="–"; exact="–"; verdict="–"
    if [[ $all == 1 ]]; then
        lp="$(wall "$bin" certify "$out/family.json" --method lp || true) s"
        exact="$(/usr/bin/time -f "%e" -o "$work/time" "$bin" certify "$out/family.json" --exact \
            > "$work/exact.txt" 2>&1 || true; tail -1 "$work/time") s"
        verdict=$(awk '
            /^certified: true/ { print "**certified**"; exit }
            /^FAILED:/ {
                check = $0; sub(/^FAILED: /, "", check); sub(/ fails exactly.*/, "", check)
                by = $0; sub(/.*violated by /, "", by); sub(/ .*/, "", by)
                print "fails: " check " by " by; exit
            }' "$work/exact.txt" | sed 's/|/\\|/g' || true)
    fi
    echo "| $name | $design s | $fast s | $checks s | $ratio | $lp | $exact | $verdict |"
done
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
