#!/usr/bin/env bash
# BENCHMARKS.md from one run: every benchmark the file reports (criterion, the `stmpc
# scale` studies, certification, the service's load generator, the Python package),
# each section with its command, date, commit, load average and targets.
#
#   flock /tmp/stmpc-build.lock benches/scripts/benchmarks.sh [--quick] [--only S[,S]] [--out FILE]
#
# --quick   short criterion measurements, 1 repetition, small sizes: to test this script
#           in a few minutes (the file's header says "quick").
# --only    measure these sections again and keep the others from the existing file
#           (sections: geometry engine graph families fleet-precompute tm online
#           dimension certification service python).
# --out     write FILE instead of BENCHMARKS.md.
#
# Run from anywhere in the repository, under the build lock (it builds first, then
# times; nothing else should run). Raw outputs and logs go to target/benchmarks/.
# The python section needs the package built into target/venv (see docs/python.md);
# without it the section says so. compare_sets.py also needs pypoman and polytope.
set -euo pipefail
cd "$(git rev-parse --show-toplevel)"

mode=full only="" out=BENCHMARKS.md
while [[ $# -gt 0 ]]; do
    case "$1" in
        --quick) mode=quick ;;
        --only) only="$2"; shift ;;
        --out) out="$2"; shift ;;
        -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
        *) echo "unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done

tools=benches/tools/benchmarks.py
mapfile -t all < <(python3 -c "import sys; sys.path.insert(0, 'benches/tools'); import benchmarks; print('\n'.join(s for s, _ in benchmarks.SECTIONS))")
if [[ -n $only ]]; then
    IFS=, read -r -a sections <<< "$only"
    for s in "${sections[@]}"; do
        [[ " ${all[*]} " == *" $s "* ]] || { echo "unknown section $s (known: ${all[*]})" >&2; exit 2; }
    done
else
    sections=("${all[@]}")
fi

# Seconds per section, full and quick mode (measured on the 2-core machine), for the estimate.
declare -A est_full=([geometry]=60 [engine]=100 [graph]=50 [families]=5 [fleet-precompute]=8
    [tm]=20 [online]=5 [dimension]=300 [certification]=230 [service]=75 [python]=75)
declare -A est_quick=([geometry]=25 [engine]=70 [graph]=15 [families]=2 [fleet-precompute]=3
    [tm]=15 [online]=1 [dimension]=20 [certification]=6 [service]=5 [python]=45)
total=0
for s in "${sections[@]}"; do
    if [[ $mode == quick ]]; then total=$((total + est_quick[$s])); else total=$((total + est_full[$s])); fi
done
echo "benchmarks.sh: $mode mode, sections ${sections[*]}: about $((total / 60)) min $((total % 60)) s after the build"

raw=target/benchmarks
rm -rf "$raw"
mkdir -p "$raw"
bin=target/release/stmpc
export CARGO_PROFILE_RELEASE_DEBUG=0 CARGO_PROFILE_BENCH_DEBUG=0

echo "benchmarks.sh: building"
cargo build --release -q -p stmpc-service --example loadgen
cargo build --release -q -p stmpc-engine --example design
cargo build --release -q -p stmpc-apps
if [[ " ${sections[*]} " == *" geometry "* || " ${sections[*]} " == *" engine "* || " ${sections[*]} " == *" graph "* ]]; then
    cargo bench -q -p stmpc-benches --no-run
fi

if [[ $mode == quick ]]; then
    crit=(--warm-up-time 0.2 --measurement-time 0.3 --noplot)
    reps=1 online_steps=20000 tm_steps=3 dim=(--budget-s 3 --steps 2) cert=(1)
    lookup=(--requests 1000) mixed_s=3 py_sets=(--sets 3 --polytope-sets 1) dask_classes=(--classes 2)
else
    crit=(--warm-up-time 0.5 --measurement-time 1.5 --noplot)
    reps=5 online_steps=1000000 tm_steps=30 dim=() cert=(--all 3)
    lookup=(--requests 10000) mixed_s=60 py_sets=(--sets 40 --polytope-sets 1) dask_classes=(--classes 8)
fi

# run DIR FILE COMMAND...: record the command line, run it with its stdout in DIR/FILE.
run() {
    local dir=$1 file=$2; shift 2
    printf '%s\n' "$*" >> "$dir/commands"
    "$@" > "$dir/$file" 2>> "$dir/log"
}

section_criterion() {
    local d=$1 bench=$2
    printf 'cargo bench -p stmpc-benches --bench %s -- %s\n' "$bench" "${crit[*]}" >> "$d/commands"
    CRITERION_HOME="$PWD/$d/criterion" cargo bench -q -p stmpc-benches --bench "$bench" -- "${crit[@]}" \
        > "$d/criterion.txt" 2>> "$d/log"
}
section_geometry() { section_criterion "$1" geometry; }
section_engine() { section_criterion "$1" engine; }
section_graph() { section_criterion "$1" graph; }
section_families() {
    run "$1" families.json "$bin" scale families --json --quiet --reps "$reps" --out "$1/out"
    run "$1" families_x20.json "$bin" scale families --json --quiet --reps "$reps" --x-scale 20 --out "$1/out20"
}
section_fleet-precompute() {
    run "$1" fleet.json "$bin" scale fleet-precompute --json --quiet --reps "$reps" --served --out "$1/out"
}
section_tm() { run "$1" tm.json "$bin" scale tm --json --quiet --steps "$tm_steps" --out "$1/out"; }
section_online() { run "$1" online.json "$bin" scale online --json --quiet --steps "$online_steps" --out "$1/out"; }
section_dimension() {
    run "$1" dimension.json "$bin" scale dimension --json --quiet --facet-budget 2000 "${dim[@]}" --out "$1/out"
}
section_certification() { run "$1" certification.txt benches/scripts/certification.sh "${cert[@]}"; }
section_service() {
    local lg=target/release/examples/loadgen
    run "$1" lookup.txt "$lg" lookup --family small --client both --ceiling "${lookup[@]}"
    run "$1" mixed.txt "$lg" mixed --clients 64 --seconds "$mixed_s"
}
section_python() {
    local py=target/venv/bin/python
    if ! [[ -x $py ]] || ! "$py" -c "import stmpc" 2>> "$1/log"; then
        echo "the package is not installed in target/venv (build it with maturin develop --release, docs/python.md)" \
            > "$1/skipped.txt"
        echo "(not run)" >> "$1/commands"
        return 0
    fi
    run "$1" bench_stmpc.txt "$py" benches/python/bench_stmpc.py
    if "$py" -c "import dask.distributed" 2>> "$1/log"; then
        run "$1" bench_dask.txt "$py" benches/python/bench_dask.py "${dask_classes[@]}"
    else
        echo "dask[distributed] is not installed in target/venv" > "$1/dask_skipped.txt"
    fi
    if "$py" -c "import pypoman, polytope" 2>> "$1/log"; then
        run "$1" compare_sets.txt "$py" benches/python/compare_sets.py "${py_sets[@]}"
    else
        echo "pypoman and polytope are not installed in target/venv (compare_sets.py names them)" \
            > "$1/compare_skipped.txt"
    fi
}

loadavg() { cut -d' ' -f1-3 /proc/loadavg; }
# Up to 60 s for the 1-minute load average to fall to the core count (the previous
# section's own load, e.g. the service's 64 clients, lingers in it).
settle() {
    local n
    n=$(nproc)
    for _ in $(seq 30); do
        awk -v n="$n" '{ exit !($1 > n) }' /proc/loadavg || return 0
        sleep 2
    done
}
commit=$(git rev-parse HEAD)
[[ -z $(git status --porcelain --untracked-files=no) ]] || commit="$commit (with uncommitted changes)"
start=$(date +%s)
for s in "${sections[@]}"; do
    d=$raw/$s
    mkdir -p "$d"
    : > "$d/commands"
    settle
    l0=$(loadavg) t0=$(date +%s.%N) day=$(date -u '+%Y-%m-%d %H:%M UTC')
    echo "benchmarks.sh: $s (load $l0)"
    status=0
    "section_$s" "$d" || status=$?
    cat > "$d/meta" <<EOF
date=$day
commit=$commit
mode=$mode
seconds=$(awk -v a="$(date +%s.%N)" -v b="$t0" 'BEGIN {printf "%.1f", a - b}')
load_start=$l0
load_end=$(loadavg)
status=$status
EOF
    [[ $status == 0 ]] || echo "benchmarks.sh: $s failed ($status), see $d/log" >&2
    python3 "$tools" render "$s" "$raw"
done

mem=$(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo)
cpu=$(awk -F': ' '/model name/ {print $2; exit}' /proc/cpuinfo)
mkdir -p "$raw/header"
cat > "$raw/header/meta" <<EOF
nproc=$(nproc)
cpu=CPU model "$cpu" (/proc/cpuinfo)
memory=$mem
rustc=$(rustc --version)
commit=$commit
date=$(date -u '+%Y-%m-%d %H:%M UTC')
mode=$([[ $mode == quick ]] && echo '**--quick** (short criterion measurements, 1 repetition, small sizes: a test of the script, not reference numbers)' || echo full)
seconds=$(( $(date +%s) - start ))
EOF
printf '%s\n' "${sections[@]}" > "$raw/sections"
python3 "$tools" assemble "$out" "$raw"
echo "benchmarks.sh: wrote $out in $(( $(date +%s) - start )) s of measurement (estimate was $total s)"
