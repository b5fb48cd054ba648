#!/usr/bin/env bash
# Cross-check of fcmsim's e-puck motion against ARGoS 3 itself (issue 28, finding 6; figures in
# docs/motion-model.md). Not part of CI.
#
#   scripts/argos-crosscheck/run.sh ARGOS_SOURCE [--trials N] [--seconds S] [--noise X]
#                                   [--first-seed K] [--scratch DIR] [--jobs J]
#
# ARGOS_SOURCE is a checkout of the ARGoS 3 repository (ilpincy/argos3 on GitHub) at tag
# 3.0.0-beta56, the version the study used: the folder that holds `src/` (this script cannot
# download it). Its build needs cmake, g++, Lua 5.3 and FreeImage:
#   apt-get install cmake g++ liblua5.3-dev lua5.3 libfreeimage-dev libfreeimageplus-dev
#
# What it does, in a scratch folder (default: a new one under /tmp; --scratch to reuse a build):
# 1. builds ARGoS (release, no Qt viewer, no docs) and only what an e-puck in the 2D dynamics
#    engine needs, then the walker controller and loop functions of walker.cpp against it;
# 2. runs fcmsim's walker (examples/walker.rs: the `no_knowledge` graph, one robot in the
#    four-room world) with each motion model, writing each trial's scene (walls, cylinders,
#    target, rooms, start pose);
# 3. replays every scene in ARGoS with the built-in e-puck (rays at fcmsim's angles, fcmsim's
#    IR response, uniform IR noise of the same half-width) and the same controller;
# 4. prints both simulators' statistics: room changes per 1000 s, target found and median
#    first-find time, and how the walker leaves a straight wall (exit angle, stand-off) for
#    approaches of 20 to 80 degrees.
# Defaults: 20 trials of 20000 s, noise 0.05 (finding 6 used 120 trials), seeds from 0.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"

src="${1:-}"
[ -n "$src" ] && shift || true
trials=20 seconds=20000 noise=0.05 first=0 scratch="" jobs=1
while [ $# -gt 0 ]; do
    case "$1" in
        --trials) trials="$2"; shift 2 ;;
        --seconds) seconds="$2"; shift 2 ;;
        --noise) noise="$2"; shift 2 ;;
        --first-seed) first="$2"; shift 2 ;;
        --scratch) scratch="$2"; shift 2 ;;
        --jobs) jobs="$2"; shift 2 ;;
        *) echo "run.sh: unknown argument \`$1\`" >&2; exit 2 ;;
    esac
done
if [ -z "$src" ] || [ ! -f "$src/src/CMakeLists.txt" ]; then
    sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//' >&2
    echo "run.sh: give the ARGoS source folder (the one with src/CMakeLists.txt)" >&2
    exit 2
fi
src="$(cd "$src" && pwd)"
for tool in cmake g++ python3 cargo; do
    command -v "$tool" >/dev/null || { echo "run.sh: $tool is needed" >&2; exit 1; }
done
scratch="${scratch:-$(mktemp -d /tmp/argos-crosscheck.XXXXXX)}"
mkdir -p "$scratch/build" "$scratch/scenes" "$scratch/runs"
echo "run.sh: scratch folder $scratch"

# 1. ARGoS, then the walker library. NOTE: two fixes for Debian 12's GCC 12, both tried here:
# - beta56's dynamics3d_magnetism_plugin.h uses std::numeric_limits without <limits>, which
#   GCC 12 no longer brings in: included for all;
# - ARGoS compiles as C++11 unless it finds Qt (ARGoSBuildFlags.cmake; ARGoSCheckQTOpenGL.cmake
#   raises it to 14), but the e-puck's dynamics3d model uses std::make_unique (C++14): without
#   Qt its plugin fails ("'make_unique' is not a member of 'std'"). Its target alone is
#   compiled as C++14 (same compiler and library, so the same ABI as the rest).
# Each step is skipped when its output is there (a rerun with --scratch only runs the replay).
build="$scratch/build"
if [ ! -f "$build/Makefile" ]; then
    (cd "$build" && cmake -DCMAKE_BUILD_TYPE=Release -DARGOS_DOCUMENTATION=OFF \
        -DARGOS_FORCE_NO_QTOPENGL=ON -DARGOS_INSTALL_LDSOCONF=OFF \
        -DCMAKE_CXX_FLAGS="-include limits" "$src/src" >"$scratch/cmake.log")
fi
epuck_flags="$build/plugins/robots/e-puck/CMakeFiles/argos3plugin_simulator_epuck.dir/flags.make"
sed -i 's/-std=c++11/-std=c++14/; s/-std=gnu++11/-std=gnu++14/' "$epuck_flags"
if [ ! -x "$build/core/argos3" ] || [ ! -f "$build/plugins/robots/e-puck/libargos3plugin_simulator_epuck.so" ]; then
    echo "run.sh: building ARGoS (log: $scratch/make.log; about an hour on two busy cores)"
    (cd "$build" && make -j"$jobs" argos3 argos3plugin_simulator_epuck >"$scratch/make.log" 2>&1) || {
        echo "run.sh: the ARGoS build failed; the end of $scratch/make.log:" >&2
        grep -B2 -A3 'error' "$scratch/make.log" | tail -30 >&2
        exit 1
    }
fi
lib="$scratch/libfcmsim_walker.so"
# ARGoS's headers include <lua.h> (Debian: /usr/include/lua5.3).
lua_cflags="$(pkg-config --cflags lua5.3 2>/dev/null || echo -I/usr/include/lua5.3)"
# shellcheck disable=SC2086
g++ -O2 -std=c++14 -shared -fPIC -I"$src/src" -I"$build" $lua_cflags "$here/walker.cpp" -o "$lib" \
    -L"$build/core" -L"$build/plugins/robots/e-puck" -L"$build/plugins/robots/generic" \
    -L"$build/plugins/simulator/entities" \
    -largos3core_simulator -largos3plugin_simulator_epuck -largos3plugin_simulator_genericrobot \
    -largos3plugin_simulator_entities
# setup_env.sh appends to LD_LIBRARY_PATH, which may be unset (this script runs with -u).
export LD_LIBRARY_PATH="${LD_LIBRARY_PATH:-}"
. "$build/setup_env.sh"
# beta56 has no -z (no-visualisation) flag: a build without Qt has no viewer, and the scenes
# name none.
argos() { "$build/core/argos3" -n -c "$1" 2>&1; }

# 2. fcmsim, both models (the scenes come from the first; both place the same world per seed).
cd "$repo"
cargo build --release --locked --quiet --example walker
walker="$repo/target/release/examples/walker"
common=(--noise "$noise" --trials "$trials" --first-seed "$first" --seconds "$seconds")
echo
echo "fcmsim, exact arc:"
"$walker" --motion arc "${common[@]}" --walls --argos-scenes "$scratch/scenes"
echo
echo "fcmsim, ARGoS's differential steering (sim.motion = argos):"
"$walker" --motion argos "${common[@]}" --walls

# 3. ARGoS on the same scenes.
changes=0 found=0 times=()
for ((seed = first; seed < first + trials; seed++)); do
    f="$scratch/runs/trial-$seed.argos"
    python3 "$here/scene.py" rooms "$scratch/scenes/scene-$seed.txt" $((seed + 1)) "$seconds" "$noise" "$lib" >"$f"
    line=$(argos "$f" | grep '^rooms ' || true)
    [ -n "$line" ] || { echo "run.sh: ARGoS failed on $f:"; argos "$f" | tail -20; exit 1; }
    c=$(echo "$line" | sed 's/.*changes=\([0-9]*\).*/\1/')
    t=$(echo "$line" | sed 's/.*found_tick=\(-\{0,1\}[0-9]*\).*/\1/')
    changes=$((changes + c))
    if [ "$t" -ge 0 ]; then found=$((found + 1)); times+=("$(awk -v t="$t" 'BEGIN { print t / 10 }')"); else times+=(inf); fi
done
median=$(printf '%s\n' "${times[@]}" | sed 's/^inf$/1e308/' | sort -g | awk '{ v[NR] = $1 } END { m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; printf "%.0f", m }')
echo
echo "ARGoS 3 ($(basename "$src")), built-in e-puck, dynamics2d:"
awk -v c="$changes" -v n="$trials" -v s="$seconds" -v f="$found" -v m="$median" -v noise="$noise" -v first="$first" \
    'BEGIN { printf "noise %s trials %d (seeds %d..%d) %d s each: %.2f room changes per 1000 s; found %d of %d at a median %s s (unfound counted as longest)\n", noise, n, first, first + n, s, c * 1000 / (n * s), f, n, m }'
echo "approach (deg)  exit (deg)  stand-off (mm)  ticks"
for a in 20 30 40 45 50 60 70 80; do
    f="$scratch/runs/wall-$a.argos"
    python3 "$here/scene.py" wall "$a" "$lib" >"$f"
    line=$(argos "$f" | grep '^wall ' || true)
    echo "$line" | awk -v a="$a" '{ for (i = 2; i <= NF; i++) { split($i, kv, "="); v[kv[1]] = kv[2] } if ($2 == "none") printf "%14s  did not leave the wall in 120 s\n", a; else printf "%14s  %10.1f  %14.1f  %5d\n", a, v["exit_deg"], v["standoff_mm"], v["ticks"] }'
done
