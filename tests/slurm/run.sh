#!/usr/bin/env bash
# The real-SLURM test (issue 25): a one-node SLURM cluster of Debian's slurmctld, slurmd and
# munge, private to a temporary folder (its own slurm.conf selected with SLURM_CONF, its own
# munge key and socket: nothing in /etc changes), runs the job array that `fcmsim run --slurm`
# writes for e1 with a reduced trial count in 4 shards:
#   1. submit.sh --wait: the merged trials.csv and summary.json are byte-identical to the
#      unsharded run's;
#   2. one array task cancelled midway (scancel): `fcmsim status` reports it stopped, the
#      merge job is cancelled by SLURM and `fcmsim merge` refuses, naming the shard and its
#      missing trials; `submit.sh 2 --wait` resubmits it (it resumes), and the result is
#      byte-identical again.
# The daemons (munged as the munge user, `slurmctld -D`, `slurmd -D`) are started here and
# stopped by their process ids; a trap cancels every job and stops them whatever happens.
#
# Usage: tests/slurm/run.sh [FCMSIM]   (default: target/debug/fcmsim; ./test runs it)
# Needs root (munged runs as the munge user) and the packages slurmctld slurmd slurm-client
# munge (./test installs them when missing). KEEP=1 keeps the temporary folder.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
fcmsim=$(realpath "${1:-$root/target/debug/fcmsim}")
experiment=$root/experiments/e1-prior-knowledge.ron
trials=8       # per condition: 16 trials, 4 per shard
shards=4
t0=$(date +%s)

say() { echo "slurm test: $*" >&2; }
fail() { say "FAILED: $*"; exit 1; }

[ "$(id -u)" -eq 0 ] || fail "needs root (munged runs as the munge user)"
for tool in munged mungekey slurmctld slurmd sbatch squeue scancel scontrol setpriv jq; do
    command -v "$tool" >/dev/null || fail "$tool is missing (apt-get install slurmctld slurmd slurm-client munge jq)"
done
id munge >/dev/null 2>&1 || fail "there is no munge user (the munge package makes it)"

tmp=$(mktemp -d /tmp/fcmsim-slurm.XXXXXX)
chmod 755 "$tmp"
conf=$tmp/slurm.conf
export SLURM_CONF=$conf
daemons=()    # "name pid", in start order

# Every process whose environment names this cluster's slurm.conf: the jobs' (sbatch passes
# its environment on), slurmstepd's.
ours() {
    local p
    for p in /proc/[0-9]*; do
        if { tr '\0' '\n' <"$p/environ"; } 2>/dev/null | grep -qxF "SLURM_CONF=$conf"; then
            echo "${p#/proc/}"
        fi
    done
}

stop_pid() { # pid: TERM, then KILL after 5 s
    local pid=$1 i
    kill -TERM "$pid" 2>/dev/null || return 0
    for i in $(seq 50); do
        kill -0 "$pid" 2>/dev/null || return 0
        sleep 0.1
    done
    kill -KILL "$pid" 2>/dev/null || true
}

cleanup() {
    local rc=$? i entry pid
    trap - EXIT INT TERM
    if [ -f "$conf" ] && [ ${#daemons[@]} -gt 1 ]; then
        squeue -h -o %A 2>/dev/null | sort -u | xargs -r scancel 2>/dev/null || true
        for i in $(seq 50); do
            [ -z "$(squeue -h 2>/dev/null)" ] && break
            sleep 0.2
        done
    fi
    for ((i = ${#daemons[@]} - 1; i >= 0; i--)); do
        entry=${daemons[$i]}
        stop_pid "${entry#* }"
    done
    for pid in $(ours); do
        [ "$pid" = "$$" ] || [ "$pid" = "$BASHPID" ] || stop_pid "$pid"
    done
    if [ "$rc" -ne 0 ]; then
        for log in "$tmp"/log/*.log; do
            [ -f "$log" ] && { say "--- last lines of $log"; tail -n 15 "$log" >&2; }
        done
    fi
    if [ "${KEEP:-}" = 1 ]; then
        say "kept $tmp"
    else
        rm -rf "$tmp"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

free_port() {
    local p
    while :; do
        p=$((20000 + RANDOM % 40000))
        ss -Hltn "sport = :$p" | grep -q . || ss -Hltn "sport = :$((p + 1))" | grep -q . || { echo "$p"; return; }
    done
}

# Runs a command in the background and waits for it: a signal then reaches the trap at once,
# not when a long foreground command ends.
run() {
    "$@" &
    wait $!
}

wait_for() { # seconds, what, command...: polls every 0.2 s
    local limit=$1 what=$2 i
    shift 2
    for i in $(seq $((limit * 5))); do
        "$@" >/dev/null 2>&1 && return 0
        sleep 0.2
    done
    fail "$what: not within $limit s"
}

# The unsharded run, while the cluster starts.
"$fcmsim" run "$experiment" --trials $trials -q --jobs 1 --out "$tmp/whole" &
whole=$!

# munge: a private key and socket, munged as the munge user.
install -d -o munge -g munge -m 0755 "$tmp/munge"
mungekey -c -k "$tmp/munge/munge.key" -b 1024
chown munge:munge "$tmp/munge/munge.key"
chmod 0600 "$tmp/munge/munge.key"
mkdir -p "$tmp/log" "$tmp/state" "$tmp/spool"
setpriv --reuid munge --regid munge --init-groups \
    munged -F --key-file="$tmp/munge/munge.key" --socket="$tmp/munge/munge.socket" \
    --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munge/munged.log" \
    --seed-file="$tmp/munge/munged.seed" >"$tmp/log/munged.log" 2>&1 &
daemons+=("munged $!")
wait_for 10 "munged's socket" test -S "$tmp/munge/munge.socket"

host=$(hostname -s)
port=$(free_port)
cat >"$conf" <<CONF
# A one-node cluster private to $tmp (the fcmsim SLURM test).
ClusterName=fcmsimtest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/munge.socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
PlugStackConfig=/dev/null
# sbatch --wait polls every 2 s and then every 8 s while that is under MinJobAge / 2 (with
# the default of 300 s, up to 32 s: half a minute lost per wait).
MinJobAge=10
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -D >"$tmp/log/slurmctld.out" 2>&1 &
daemons+=("slurmctld $!")
wait_for 20 "slurmctld answering" scontrol ping
slurmd -D >"$tmp/log/slurmd.out" 2>&1 &
daemons+=("slurmd $!")
wait_for 30 "the node idle" bash -c '[ "$(sinfo -h -o %T)" = idle ]'
say "cluster up (port $port) after $(($(date +%s) - t0)) s"

same() { # folder: its trials.csv and summary.json are the unsharded run's
    local f
    for f in trials.csv summary.json; do
        cmp "$tmp/whole/$f" "$1/$f" || fail "$1/$f differs from the unsharded run's"
    done
}

# 1. The whole array, waited for.
"$fcmsim" run "$experiment" --trials $trials --slurm "$tmp/a" --shards $shards --out "$tmp/a-merged" -q
for f in array.sbatch merge.sbatch submit.sh slurm.json; do
    [ -f "$tmp/a/$f" ] || fail "--slurm wrote no $f"
done
[ -x "$tmp/a/submit.sh" ] || fail "submit.sh is not executable"
grep -q -- "--array=1-$shards" "$tmp/a/array.sbatch" || fail "array.sbatch has no --array=1-$shards"
grep -qF "$fcmsim run $experiment --trials $trials" "$tmp/a/array.sbatch" ||
    fail "array.sbatch does not run $fcmsim on $experiment"
run timeout 90 "$tmp/a/submit.sh" --wait >"$tmp/a.out" 2>&1 || { cat "$tmp/a.out" >&2; fail "submit.sh --wait failed"; }
wait "$whole" || fail "the unsharded run failed"
same "$tmp/a-merged"
grep -q "^array job [0-9]*: shards 1-$shards of $shards" "$tmp/a.out" || { cat "$tmp/a.out" >&2; fail "submit.sh printed no array job id"; }
grep -q "Submitted batch job [0-9]*" "$tmp/a.out" || { cat "$tmp/a.out" >&2; fail "submit.sh printed no merge job id"; }
"$fcmsim" status "$tmp/a" --format json >"$tmp/a.json"
jq -e --argjson n $((2 * trials)) \
    '.done == $n and .due == $n and .merge.ok and .merged.state == "done" and ([.folders[].state] | unique) == ["done"]' \
    "$tmp/a.json" >/dev/null || { cat "$tmp/a.json" >&2; fail "status of the finished array"; }
say "1. array of $shards shards merged, identical to the unsharded run ($(($(date +%s) - t0)) s)"

# 2. One task cancelled midway.
"$fcmsim" run "$experiment" --trials $trials --slurm "$tmp/b" --shards $shards --out "$tmp/b-merged" -q
"$tmp/b/submit.sh" >"$tmp/b.out"
array=$(sed -n 's/^array job \([0-9]*\):.*/\1/p' "$tmp/b.out")
merge=$(sed -n 's/^merge job \([0-9]*\):.*/\1/p' "$tmp/b.out")
[ -n "$array" ] && [ -n "$merge" ] || { cat "$tmp/b.out" >&2; fail "submit.sh printed no job ids"; }
midway() {
    "$fcmsim" status "$tmp/b" --format json 2>/dev/null |
        jq -e '.folders[1] | .state == "running" and .done >= 1 and .done < .due' >/dev/null
}
wait_for 60 "shard 2 running with a trial done" midway
scancel "${array}_2"
wait_for 60 "the array ending" bash -c "[ -z \"\$(squeue -h -j $array)\" ]"
# slurmstepd writes its CANCELLED line to the task's log after the task leaves the queue; on a
# loaded machine that can be later than the status read below.
wait_for 30 "SLURM's CANCELLED line in shard 2's log" \
    bash -c "grep -q CANCELLED \"$tmp\"/b/logs/array-${array}_2.out"
# The merge leaves the queue without running (SLURM cancels it: --kill-on-invalid-dep).
wait_for 30 "the merge job leaving the queue" bash -c "[ -z \"\$(squeue -h -j $merge)\" ]"
if state=$(scontrol show job "$merge" 2>/dev/null | grep -o "JobState=[A-Z]*"); then
    [ "$state" = JobState=CANCELLED ] || fail "the merge job ended $state, not cancelled"
fi
[ ! -e "$tmp/b/logs/merge-$merge.out" ] && [ ! -e "$tmp/b-merged" ] ||
    fail "the merge ran although shard 2 was cancelled"
"$fcmsim" status "$tmp/b" --format json >"$tmp/b.json"
jq -e --arg resubmit "$tmp/b/submit.sh 2" '
    (.folders[1] | .shard == "2/4" and .state == "stopped" and .done < .due
        and (.missing | length) == .due - .done and (.log_last_line | test("CANCELLED")))
    and ([.folders[0,2,3].state] | unique) == ["done"]
    and (.merge.ok | not) and (.merge.message | test("shard 2/4"))
    and .resubmit == $resubmit and .merged.state == "not-started"' "$tmp/b.json" >/dev/null ||
    { cat "$tmp/b.json" >&2; fail "status after the cancel"; }
"$fcmsim" status "$tmp/b" >"$tmp/b.txt"
grep -q "shard 2/4 *stopped" "$tmp/b.txt" || { cat "$tmp/b.txt" >&2; fail "human status after the cancel"; }
missing=$(jq -r '.folders[1].missing[0] | "`\(.condition)` trial \(.trial)"' "$tmp/b.json")
if "$fcmsim" merge "$tmp"/b/shards/{1..4} --out "$tmp/b-manual" 2>"$tmp/merge.err"; then
    fail "merge of the incomplete shards succeeded"
fi
grep -q "shard 2/4" "$tmp/merge.err" && grep -qF "$missing" "$tmp/merge.err" ||
    { cat "$tmp/merge.err" >&2; fail "merge's refusal names neither shard 2/4 nor $missing"; }
[ ! -e "$tmp/b-manual" ] || fail "the refused merge created its --out"
run timeout 90 "$tmp/b/submit.sh" 2 --wait >"$tmp/b2.out" 2>&1 || { cat "$tmp/b2.out" >&2; fail "resubmitting shard 2 failed"; }
same "$tmp/b-merged"
"$fcmsim" status "$tmp/b" --format json | jq -e '.merge.ok and .merged.state == "done"' >/dev/null ||
    fail "status after the resubmission"
say "2. shard 2 cancelled midway, reported, merge refused, resubmitted: identical again ($(($(date +%s) - t0)) s)"
say "passed in $(($(date +%s) - t0)) s"
echo "slurm: 2 passed, 0 failed"
