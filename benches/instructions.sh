#!/usr/bin/env bash
# Instructions per robot-tick of every workload of issue 29's table, counted with valgrind's
# callgrind (exact, whatever the machine's load): a workload's count is the instructions of
# `fcmsim bench --seconds LONG` minus those of `--seconds SHORT`, over the robot-ticks between,
# so set-up, placement and the first tick (which grows buffers) cancel out. The plan alone is
# `cargo bench --bench plan` (`semantic_search_40_robots`), 300 minus 100 iterations of 20
# samples, per robot.
#
#   benches/instructions.sh                   # the table, default simulator parameters
#   benches/instructions.sh --set sim.motion=argos
#   benches/instructions.sh --only four-rooms # the rows whose workload starts with this
#   benches/instructions.sh --motions         # each row with the exact arc and with argos
#
# Every --set is passed to each `fcmsim bench` (not to the plan bench, which has no simulator).
# `--motions` counts every row twice, `sim.motion=arc` and `sim.motion=argos` (one column
# each; docs/motion-model.md), the two models the goals hold for.
# Needs valgrind (apt-get install valgrind). Builds the release binary and the plan bench
# first. Takes about 5 to 10 minutes on two cores per motion model (callgrind runs code about
# 50 times slower).
set -euo pipefail
cd "$(dirname "$0")/.."

sets=()
only=""
motions=""
while [ $# -gt 0 ]; do
    case "$1" in
        --set) sets+=(--set "$2"); shift 2 ;;
        --set=*) sets+=(--set "${1#--set=}"); shift ;;
        --only) only="$2"; shift 2 ;;
        --motions) motions=1; shift ;;
        -h|--help) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "instructions.sh: unknown argument \`$1\` (see --help)" >&2; exit 2 ;;
    esac
done
command -v valgrind >/dev/null || { echo "instructions.sh: valgrind is needed (apt-get install valgrind)" >&2; exit 1; }

cargo build --release --locked --quiet
bin=target/release/fcmsim
plan_bench=$(cargo bench --locked --bench plan --no-run --message-format=json 2>/dev/null \
    | sed -n 's/.*"executable":"\([^"]*\)".*/\1/p' | tail -1)

# Instructions callgrind counts for one command.
count() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null \
        | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}

# workload label, preset, robots, long s, short s
rows=(
    "four rooms|four-rooms|10|1200|600"
    "four rooms|four-rooms|40|1200|600"
    "four rooms|four-rooms|160|600|300"
    "office|office|40|1200|600"
    "office|office|1000|120|60"
    "learning swarm|learning-swarm|10|1200|600"
    "learning swarm|learning-swarm|40|1200|600"
)

echo "commit $(git rev-parse --short HEAD)$(git diff --quiet || echo ' (with uncommitted changes)'); settings: ${sets[*]:-(defaults)}"
echo
# Instructions per robot-tick of one row with extra settings.
per_tick() {
    local preset=$1 robots=$2 long=$3 short=$4 a b
    shift 4
    a=$(count "$bin" bench --preset "$preset" --robots "$robots" --seconds "$long" "${sets[@]}" "$@")
    b=$(count "$bin" bench --preset "$preset" --robots "$robots" --seconds "$short" "${sets[@]}" "$@")
    awk -v a="$a" -v b="$b" -v n="$((robots * (long - short) * 10))" 'BEGIN { printf "%.1f", (a - b) / n }'
}

if [ -n "$motions" ]; then
    echo "| workload | robots | seconds | arc | argos |"
    echo "|---|---:|---|---:|---:|"
else
    echo "| workload | robots | seconds | instructions per robot-tick |"
    echo "|---|---:|---|---:|"
fi
for row in "${rows[@]}"; do
    IFS='|' read -r label preset robots long short <<<"$row"
    case "$preset" in "$only"*) ;; *) [ -n "$only" ] && continue ;; esac
    if [ -n "$motions" ]; then
        arc=$(per_tick "$preset" "$robots" "$long" "$short" --set sim.motion=arc)
        argos=$(per_tick "$preset" "$robots" "$long" "$short" --set sim.motion=argos)
        echo "| $label | $robots | $long - $short | $arc | $argos |"
    else
        echo "| $label | $robots | $long - $short | $(per_tick "$preset" "$robots" "$long" "$short") |"
    fi
done
case "plan" in "$only"*)
    if [ -n "$plan_bench" ]; then
        a=$(count "$plan_bench" --bench semantic_search_40_robots --sample-count 20 --sample-size 300)
        b=$(count "$plan_bench" --bench semantic_search_40_robots --sample-count 20 --sample-size 100)
        per=$(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.1f", (a - b) / (20 * 200 * 40) }')
        echo "| plan alone (\`semantic_search\`) | per robot | 300 - 100 iterations | $per |"
    else
        echo "instructions.sh: the plan bench did not build" >&2
    fi
    ;;
esac
