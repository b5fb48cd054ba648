#!/usr/bin/env bash
# Regenerates experiments/results/ once (issue 28) and grades the reproduction on the committed
# root seed and on two other root seeds, so that a verdict that holds on one seed only shows
# as unstable. Not part of CI: at 200 trials this is hours of CPU on a 2-core machine (the
# committed run of e1 to e7 took about 14 minutes of wall time on 2 cores before issue 28;
# the other-seed runs below leave out e1-sensitivity and e7-lhs, which carry no published
# claims).
#
#   scripts/regenerate-results.sh [--jobs J] [--seeds "1 2"] [--only-seeds] [--scratch DIR]
#                                 [--only "NAME..."]
#
# --only limits steps 2 and 3 to the named experiments (their other-seed runs are made
# again; the other experiments' runs in SCRATCH are reused), for a change that moves only
# those; step 4 still grades every experiment.
#
# 1. cargo build --release;
# 2. every experiments/e*.ron into experiments/results/NAME (the file's own seed, 2026),
#    exactly as experiments/README.md says (skipped with --only-seeds);
# 3. every experiment with published claims again with each of --seeds into
#    SCRATCH/seed-S/NAME (default SCRATCH: target/other-seeds);
# 4. `fcmsim grade` of all three seeds side by side into SCRATCH/grades.md, and of the
#    committed results alone (the table of experiments/README.md: bless it with
#    `FCMSIM_BLESS=1 cargo test --test it experiments::readme_grades`).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
cd "$repo"

jobs=""
seeds="1 2"
only_seeds=0
only=""
scratch="target/other-seeds"
while [ $# -gt 0 ]; do
    case "$1" in
        --jobs) jobs="--jobs $2"; shift 2 ;;
        --seeds) seeds="$2"; shift 2 ;;
        --only-seeds) only_seeds=1; shift ;;
        --scratch) scratch="$2"; shift 2 ;;
        --only) only="$2"; shift 2 ;;
        *) echo "unknown option $1" >&2; exit 2 ;;
    esac
done

cargo build --release --locked
fcmsim=./target/release/fcmsim

selected() { # NAME: whether --only names it (every experiment without --only)
    [ -z "$only" ] && return 0
    case " $only " in *" $1 "*) return 0 ;; esac
    return 1
}
for name in $only; do
    [ -f "experiments/$name.ron" ] || { echo "--only: no experiments/$name.ron" >&2; exit 2; }
done

if [ "$only_seeds" = 0 ]; then
    for e in experiments/e*.ron; do
        name="$(basename "$e" .ron)"
        selected "$name" || continue
        rm -rf "experiments/results/$name"
        echo "== $name (committed seed)"
        # shellcheck disable=SC2086
        "$fcmsim" run "$e" $jobs -q --out "experiments/results/$name"
    done
fi

graded=(e1-prior-knowledge e2-general-objects e3-specific-reliance e4-learning-swarms
    e5-room-sharing e6-prior-vs-learned e7-landmarks e7-dominance)
dirs=()
for e in "${graded[@]}"; do dirs+=("experiments/results/$e"); done
for s in $seeds; do
    for e in "${graded[@]}"; do
        out="$scratch/seed-$s/$e"
        [ -n "$only" ] && selected "$e" && rm -rf "$out"
        if [ ! -f "$out/summary.json" ]; then
            rm -rf "$out"
            echo "== $e (seed $s)"
            # shellcheck disable=SC2086
            "$fcmsim" run "experiments/$e.ron" $jobs -q --seed "$s" --out "$out"
        fi
        dirs+=("$out")
    done
done

mkdir -p "$scratch"
"$fcmsim" grade "${dirs[@]}" > "$scratch/grades.md"
echo "== grades of every seed: $scratch/grades.md"
grep -E '^\*\*|unstable' "$scratch/grades.md" || true
