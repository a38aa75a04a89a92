#!/usr/bin/env bash
# A study through a real Slurm scheduler (docs/cluster.md): installs
# Debian's slurm-wlm and munge when missing, starts a single-node Slurm
# (munged, slurmctld, slurmd; its configuration and state under WORK),
# emits a tiny study (2 seeds x 2 positions x 5 ms, condition soil) with
# `study paper --emit-jobs`, submits it with sbatch (the packings' array,
# then the runs' array after it), waits with a bounded timeout, collects it,
# and checks that
#   - every task's log carries the job id sbatch gave and its SLURM_ARRAY_TASK_ID
#     (the jobs ran under Slurm, not beside it);
#   - the collected rows.csv and summary.json are byte for byte those of the
#     same study run locally (and the packings too);
#   - collecting twice writes the same bytes;
#   - a job whose manifest line is broken is listed by collect with its rerun
#     command and held by no statistic; rerun through sbatch, the study
#     collects into the local summary again.
# The daemons this script starts are stopped on exit. If the scheduler
# cannot start, it fails (exit 1) with the daemons' logs.
#
# usage: tools/slurm_ci.sh   (as root; after cargo build --release)
#   SLOPE_SIM=PATH (default target/release/slope-sim), WORK=DIR (default
#   target/ci/slurm), SLURM_CI_TIMEOUT=seconds per wait (default 900).
set -euo pipefail
cd "$(dirname "$0")/.."
bin="$(realpath "${SLOPE_SIM:-target/release/slope-sim}")"
work="${WORK:-$PWD/target/ci/slurm}"
timeout_s="${SLURM_CI_TIMEOUT:-900}"
t_start=$(date +%s)
die() {
    echo "error: $*" >&2
    exit 1
}
say() { printf '[slurm_ci %3ds] %s\n' "$(($(date +%s) - t_start))" "$*"; }

[ "$(id -u)" = 0 ] || die "run as root: it installs packages and starts munged, slurmctld and slurmd"
[ -x "$bin" ] || die "$bin not found; run cargo build --release first"

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
t_installed=$(date +%s)

rm -rf "$work"
state="$work/state"
mkdir -p "$state/ctld" "$state/d"
host="$(hostname -s)"
cpus="$(nproc)"
mem_mb="$(awk '/MemTotal/ {print int($2 / 1024)}' /proc/meminfo)"
export SLURM_CONF="$state/slurm.conf"
cat >"$SLURM_CONF" <<EOF
# Single node, no cgroups, no accounting: the jobs' arrays, their
# dependency and their logs are what the check needs.
ClusterName=slopeci
SlurmctldHost=$host
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmUser=root
SlurmdUser=root
ReturnToService=2
MpiDefault=none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/d
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
NodeName=$host CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

munged_pid=""
stop_daemons() {
    set +e
    local pids=() p
    for f in "$state/slurmd.pid" "$state/slurmctld.pid"; do
        p="$(cat "$f" 2>/dev/null)"
        if [ -n "$p" ] && kill "$p" 2>/dev/null; then pids+=("$p"); fi
    done
    if [ -n "$munged_pid" ] && kill "$munged_pid" 2>/dev/null; then pids+=("$munged_pid"); fi
    for p in "${pids[@]}"; do
        for _ in $(seq 100); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -0 "$p" 2>/dev/null && echo "warning: daemon $p is still running 10 s after SIGTERM" >&2
    done
    return 0
}
trap stop_daemons EXIT
logs() {
    for f in "$state"/*.log; do
        echo "--- $f" >&2
        tail -n 30 "$f" >&2 || true
    done
}

# munged runs as user munge, with its key and /run/munge owned by munge.
if [ ! -s /etc/munge/munge.key ]; then
    runuser -u munge -- mungekey --create --keyfile=/etc/munge/munge.key ||
        die "no /etc/munge/munge.key and mungekey could not create one"
fi
install -d -o munge -g munge -m 0755 /run/munge
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    say "munged is already running; using it (and leaving it running)"
else
    runuser -u munge -- munged || die "munged did not start (see /var/log/munge/munged.log)"
    munged_pid="$(cat /run/munge/munged.pid)"
    munge -n | unmunge >/dev/null || die "munged started but a credential does not round-trip"
fi
slurmctld || { logs; die "slurmctld did not start"; }
slurmd || { logs; die "slurmd did not start"; }
up=""
for _ in $(seq 60); do
    if sinfo -h -n "$host" -o %T 2>/dev/null | grep -qx idle; then up=yes; break; fi
    sleep 0.5
done
[ -n "$up" ] || { sinfo >&2 || true; logs; die "the Slurm node $host is not idle 30 s after starting the daemons"; }
say "Slurm is up: node $host, $cpus CPUs, partition main"

# Waits until none of the given jobs is queued or running.
wait_jobs() {
    local ids="$1" deadline=$(($(date +%s) + timeout_s))
    while squeue -h -j "$ids" -o %i 2>/dev/null | grep -q .; do
        if [ "$(date +%s)" -gt "$deadline" ]; then
            squeue >&2 || true
            scancel "${ids//,/ }" || true
            logs
            die "jobs $ids are not done after ${timeout_s} s"
        fi
        scontrol ping >/dev/null || { logs; die "slurmctld stopped answering"; }
        sleep 1
    done
}

study_args=(--condition soil --seeds 1..2 --positions B,D --duration 5ms)
study="$work/study"
local_dir="$work/local"
"$bin" study paper "${study_args[@]}" --emit-jobs "$study" --slurm-partition main --slurm-mem 1G -q
ids="$(bash "$study/slurm/submit.sh")" || { logs; die "submit.sh failed"; }
read -r prep runs <<<"$ids"
[ -n "${runs:-}" ] || die "submit.sh did not print two job ids: $ids"
say "submitted: packings $prep, runs $runs (after $prep)"
wait_jobs "$prep,$runs"
t_ran=$(date +%s)
say "both arrays are done"

# Every task ran under Slurm: its log names this submission and its task.
n_prep=$(ls "$study"/logs/prepare-*.log | wc -l)
n_runs=$(ls "$study"/logs/runs-*.log | wc -l)
[ "$n_prep" = 2 ] && [ "$n_runs" = 4 ] || die "expected 2 packing and 4 run logs, found $n_prep and $n_runs"
check_log() { # LOG JOBID TASK
    grep -q "^slope job: SLURM_ARRAY_JOB_ID=$2 SLURM_ARRAY_TASK_ID=$3 " "$1" ||
        die "$1 does not carry SLURM_ARRAY_JOB_ID=$2 SLURM_ARRAY_TASK_ID=$3: the job did not run under this submission"
    tail -n 1 "$1" | grep -qx "exit status: 0" || { cat "$1" >&2; die "$1: the job failed"; }
}
for i in 0 1; do check_log "$study/logs/prepare-$i.log" "$prep" "$i"; done
for i in 0 1 2 3; do check_log "$study/logs/runs-$i.log" "$runs" "$i"; done

"$bin" study collect "$study" -q
report=(rows.csv summary.json summary.md angles.svg index.html)
mkdir -p "$work/first"
for f in "${report[@]}"; do cp "$study/$f" "$work/first/$f"; done
"$bin" study collect "$study" -q
for f in "${report[@]}"; do
    cmp "$study/$f" "$work/first/$f" || die "$f differs between two collects"
done
say "collected twice, the same bytes"

t_local=$(date +%s)
"$bin" study paper "${study_args[@]}" --out "$local_dir" --jobs 2 -q
t_local_done=$(date +%s)
same() { # FILE
    cmp "$study/$1" "$local_dir/$1" || {
        diff "$study/$1" "$local_dir/$1" | head -n 20 >&2 || true
        die "$1 collected from Slurm differs from the local run's"
    }
}
for f in rows.csv summary.json summary.md; do same "$f"; done
[ "$(wc -l <"$study/rows.csv")" = 5 ] || die "rows.csv should hold 4 runs"
# The packings' logs differ only in their wall time; their frames must not.
topo="$(dirname "$bin")/slope-topo"
for s in 1 2; do
    for d in "$study" "$local_dir"; do
        "$topo" export "$d/packings/seed-$s.mcap" --format csv --out "$d/packing-$s-csv" -q >/dev/null
    done
    diff -r "$study/packing-$s-csv" "$local_dir/packing-$s-csv" >/dev/null ||
        die "the packing of seed $s prepared under Slurm differs from the local one"
done
say "the collected rows and summary are the local run's, byte for byte (and the packings' frames)"

# A broken manifest line: the run's packing path does not exist.
first_run=3 # jobs.txt: 2 packings, then the runs; the runs' task 0
good_line="$(sed -n "${first_run}p" "$study/jobs.txt")"
sed -i "${first_run}s|--packing [^ ]*|--packing /nonexistent/packed.mcap|" "$study/jobs.txt"
[ "$(sed -n "${first_run}p" "$study/jobs.txt")" != "$good_line" ] || die "the manifest line was not broken"
rm -rf "$study/runs/soil/seed-1/B"
broken=$(sbatch --parsable --array=0 "$study/slurm/runs.sbatch")
wait_jobs "${broken%%;*}"
grep -q "^exit status: [1-9]" "$study/logs/runs-0.log" || { cat "$study/logs/runs-0.log" >&2; die "the broken job did not fail"; }
if "$bin" study collect "$study" -q 2>"$work/collect-broken.txt"; then
    die "collect succeeded although a job failed"
fi
cat "$work/collect-broken.txt"
grep -q "^missing: soil seed 1 B: " "$work/collect-broken.txt" || die "collect does not list the broken job"
grep -qxF "  rerun: $good_line" "$work/collect-broken.txt" || die "collect does not give the broken job's rerun command"
grep -q "^rerun on the cluster: sbatch --array=0 $study/slurm/runs.sbatch$" "$work/collect-broken.txt" ||
    die "collect does not give the sbatch line that reruns it"
[ "$(wc -l <"$study/rows.csv")" = 4 ] || die "rows.csv should hold 3 runs without the broken one"
! grep -q "^soil,1,B," "$study/rows.csv" || die "rows.csv holds the broken job"
grep -q '"soil seed 1 B: ' "$study/summary.json" || die "summary.json does not say it lacks the broken job"
grep -q '"runs": 3,' "$study/summary.json" || die "the summary does not count 3 runs"
grep -q "^Missing: 1 of 4 planned runs" "$study/summary.md" || die "summary.md does not say what it lacks"
say "the broken job is listed with its rerun command; no statistic holds it"

# Rerun it as collect says (the manifest emitted again, the one task resubmitted).
"$bin" study paper "${study_args[@]}" --emit-jobs "$study" --slurm-partition main --slurm-mem 1G -q
rerun=$(sbatch --parsable --array=0 "$study/slurm/runs.sbatch")
wait_jobs "${rerun%%;*}"
check_log "$study/logs/runs-0.log" "${rerun%%;*}" 0
"$bin" study collect "$study" -q
for f in rows.csv summary.json summary.md; do same "$f"; done
say "rerun through sbatch, the study collects into the local summary again"

t_end=$(date +%s)
say "done: $((t_end - t_start)) s in all (install $((t_installed - t_start)) s, Slurm arrays $((t_ran - t_installed)) s incl. start-up, local run $((t_local_done - t_local)) s)"
