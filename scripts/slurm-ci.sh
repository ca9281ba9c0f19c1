#!/usr/bin/env bash
# The README's Slurm job array, for real, on a one-node Slurm cluster on
# localhost. Usage (as root): scripts/slurm-ci.sh [path/to/sdsweep]
#
#  1. installs Debian's slurm-wlm and munge if they are missing (apt-get);
#  2. starts munged, slurmctld and slurmd by hand (no systemd, no cgroups:
#     proctrack/linuxproc, task/none), the cluster's config, state, spool,
#     logs and pid files under $SLURM_CI_DIR (default /tmp/sdsweep-slurm-ci),
#     and waits (with a timeout) for the node to be idle;
#  3. submits scripts/slurm-array.sbatch, the script the README shows (this
#     script checks that it is the README's copy), with `sbatch --wait`:
#     4 tasks, one shard each, each with its own --run-dir;
#  4. once task 0 has finished chunks on disk, `scontrol requeue`s it (the
#     running task is killed); its rerun must resume from its run directory
#     (it logs "restart 1" and "--resume run-0: reused K finished chunks ...,
#     computed M" with K >= 1 and M >= 1);
#  5. merges the shards with `sdsweep merge` and compares them byte for
#     byte (cmp) with the same sweep run unsharded, outside Slurm;
#  6. prints the wall time of every phase, stops the daemons (only those
#     whose pid files are under $SLURM_CI_DIR: the ones this script started)
#     and exits nonzero, with the daemons' and the tasks' logs, on any
#     failure.
# Idempotent: a rerun skips the install, stops what an earlier run left
# running and starts a fresh cluster.
set -Eeuo pipefail

REPO=$(cd "$(dirname "$0")/.." && pwd)
ARRAY=$REPO/scripts/slurm-array.sbatch
D=${SLURM_CI_DIR:-/tmp/sdsweep-slurm-ci}
BIN=${1:-${CARGO_TARGET_DIR:-$REPO/target}/release/sdsweep}
H=$(hostname -s)
VICTIM=0                  # the array task that is killed and requeued
TIMEOUT=240               # seconds the job array may take, requeue included
T0=$(date +%s.%N)
W=""                      # the test's working directory
J=""                      # the array's job id

now() { date +%s.%N; }
since() { awk -v a="$(now)" -v b="$1" 'BEGIN { printf "%.1f", a - b }'; }
log() { echo "[slurm-ci $(since "$T0")s] $*"; }
die() { echo "slurm-ci: FAIL: $*" >&2; exit 1; }
trap 'echo "slurm-ci: FAIL: exit $? at line $LINENO: $BASH_COMMAND" >&2' ERR

alive() { # pid file -> true while its process runs (and is no zombie)
  local p
  [ -s "$1" ] && p=$(cat "$1") && [ -d "/proc/$p" ] &&
    [ "$(cut -d' ' -f3 "/proc/$p/stat" 2>/dev/null)" != Z ]
}

dump_logs() {
  echo "===== slurm-ci: diagnostics =====" >&2
  { sinfo -N -l; squeue -l; [ -n "$J" ] && scontrol show job "$J"; } >&2 2>&1 || true
  for f in "$D"/slurmctld.log "$D"/slurmd.log; do
    if [ -f "$f" ]; then echo "----- tail -n 60 $f" >&2; tail -n 60 "$f" >&2; fi
  done
  if [ -n "$W" ] && [ -d "$W" ]; then
    for f in "$W"/slurm-*.out "$W"/sbatch.err "$W"/reference.err; do
      if [ -f "$f" ]; then echo "----- $f" >&2; cat "$f" >&2; fi
    done
    echo "----- the test's files are kept in $W" >&2
  fi
}

down() { # stops the daemons whose pid files are under $D (and waits for them)
  local f p pids=()
  for f in slurmctld slurmd munged; do
    if alive "$D"/$f.pid; then pids+=("$(cat "$D"/$f.pid)"); fi
  done
  if alive "$D"/slurmctld.pid; then
    # This cluster's jobs (an earlier, killed run's too): a slurmd shutdown
    # would leave their processes running.
    squeue -h -o %A 2>/dev/null | sort -u | xargs -r scancel 2>/dev/null || true
    for _ in $(seq 1 60); do
      [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.5
    done
    scontrol shutdown >/dev/null 2>&1 || true    # stops slurmctld and slurmd
  fi
  if alive "$D"/munged.pid; then kill "$(cat "$D"/munged.pid)" || true; fi
  running() { [ -d "/proc/$1" ] && [ "$(cut -d' ' -f3 "/proc/$1/stat" 2>/dev/null)" != Z ]; }
  for p in "${pids[@]}"; do
    for _ in $(seq 1 80); do running "$p" || break; sleep 0.25; done
    if running "$p"; then kill "$p" 2>/dev/null || true; sleep 1; fi
    if running "$p"; then kill -9 "$p" 2>/dev/null || true; fi
  done
  rm -f "$D"/slurmctld.pid "$D"/slurmd.pid "$D"/munged.pid
}

on_exit() {
  local rc=$?
  trap - ERR
  set +e
  [ "$rc" = 0 ] || dump_logs
  down
  if [ "$rc" = 0 ]; then
    if [ -n "$W" ]; then rm -rf "$W"; fi
    log "daemons stopped; slurm-ci OK"
  else
    echo "slurm-ci: FAILED (exit $rc) after $(since "$T0") s" >&2
  fi
  exit "$rc"
}

[ "$(id -u)" = 0 ] || die "run as root (apt-get, munged, slurmctld, slurmd)"
[ -x "$BIN" ] || die "no sdsweep binary at $BIN: build it first (cargo build --release --bin sdsweep) or pass its path"
# The README shows the script this test submits: the same bytes.
readme_copy=$(awk '/^```bash$/ { b = 1; s = ""; next }
                   b && /^```$/ { if (s ~ /#SBATCH/) printf "%s", s; b = 0; next }
                   b { s = s $0 "\n" }' "$REPO"/README.md)
[ "$readme_copy" = "$(cat "$ARRAY")" ] ||
  die "README.md's Slurm job array is not scripts/slurm-array.sbatch; copy the file into the README's bash block"

# ---------------------------------------------------------------- install --
t=$(now)
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null ||
   ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
  log "installing slurm-wlm and munge (apt-get)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get -o DPkg::Lock::Timeout=300 update -qq
  apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi
log "slurm-wlm $(dpkg-query -W -f '${Version}' slurm-wlm), munge $(dpkg-query -W -f '${Version}' munge); install $(since "$t") s"

# ---------------------------------------------------------------- daemons --
t=$(now)
trap on_exit EXIT
down                                  # what an earlier run left running
mkdir -p "$D" /etc/slurm
rm -rf "$D"/test.*                    # an earlier run's files (kept if it failed)
rm -rf "$D"/state "$D"/spool
mkdir -p "$D"/state "$D"/spool
for f in slurmctld slurmd; do
  if [ -f "$D"/$f.log ]; then mv "$D"/$f.log "$D"/$f.log.old; fi
done

[ -s /etc/munge/munge.key ] || mungekey --create --keyfile=/etc/munge/munge.key
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key
install -d -o munge -g munge -m 0755 /run/munge
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged --force
  cp /run/munge/munged.pid "$D"/munged.pid      # ours: down stops it
  munge -n | unmunge >/dev/null || die "munged started but munge -n | unmunge fails"
fi

# One node (this host, as slurmd -C sees it), no cgroups, no accounting; a
# requeued task reruns about 12 s later (cred_expire=10, sched_interval=2).
NODE=$(slurmd -C | head -n1)
cat > /etc/slurm/slurm.conf <<EOF
ClusterName=sdsweep-ci
SlurmctldHost=$H(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=cred_expire=10
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MailProg=/bin/true
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2,bf_interval=2
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
KillWait=10
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
$NODE NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld                             # both daemonize and write their pid files
slurmd
st=""
for _ in $(seq 1 120); do             # up to 60 s
  st=$(sinfo -h -N -n "$H" -o %t 2>/dev/null || true)
  case "$st" in
    idle) break ;;
    down*|drain*|drng*) scontrol update NodeName="$H" State=RESUME 2>/dev/null || true ;;
  esac
  sleep 0.5
done
[ "$st" = idle ] || die "node $H never became idle (state '$st')"
alive "$D"/slurmctld.pid || die "slurmctld is not running"
alive "$D"/slurmd.pid || die "slurmd is not running"
log "munged, slurmctld, slurmd up; node $H idle ($(echo "$NODE" | grep -o 'CPUs=[0-9]*')); $(since "$t") s"

# ------------------------------------------------------ the job array run --
W=$(mktemp -d "$D/test.XXXXXX")
mkdir "$W"/bin
cp "$BIN" "$W"/bin/sdsweep            # the tasks find `sdsweep` on PATH
export PATH="$W/bin:$PATH"
export XDG_RUNTIME_DIR="$W/xdg"
mkdir -m 700 "$XDG_RUNTIME_DIR"
cd "$W"

t=$(now)
sbatch --parsable --wait "$ARRAY" > sbatch.out 2> sbatch.err &
SB=$!
for _ in $(seq 1 100); do
  [ -s sbatch.out ] && break
  kill -0 "$SB" 2>/dev/null || break
  sleep 0.1
done
J=$(head -n1 sbatch.out | cut -d';' -f1)
[ -n "$J" ] || die "sbatch printed no job id"
log "submitted $ARRAY as job $J: sbatch --wait"

# Kill task $VICTIM mid-run: once run.json records a finished chunk (its
# files are on disk before run.json names them).
V=${J}_$VICTIM
deadline=$(( $(date +%s) + 120 ))
while :; do
  chunks=$(grep -c '"checksums":' run-$VICTIM/run.json 2>/dev/null || true)
  state=$(squeue -h -j "$V" -o %t 2>/dev/null || true)
  [ "$state" = R ] && [ "${chunks:-0}" -ge 1 ] && break
  [ -f run-$VICTIM/run.json ] && grep -q '"complete": *\[' run-$VICTIM/run.json &&
    die "task $V finished before it could be killed: the sweep is too short for this machine"
  if ! kill -0 "$SB" 2>/dev/null; then
    rc=0; wait "$SB" || rc=$?
    die "sbatch --wait exited $rc before task $V could be killed (the tasks' logs follow)"
  fi
  [ "$(date +%s)" -lt "$deadline" ] || die "task $V recorded no finished chunk in 120 s (state '$state')"
  sleep 0.1
done
scontrol requeue "$V"
log "task $V running, $chunks finished chunks in run-$VICTIM/run.json: scontrol requeue $V"

T_QUEUE=""                            # when the array left the queue
while kill -0 "$SB" 2>/dev/null; do
  [ "$(since "$t" | cut -d. -f1)" -lt "$TIMEOUT" ] || { scancel "$J"; die "job $J not done after $TIMEOUT s"; }
  [ -z "$T_QUEUE" ] && [ -z "$(squeue -h -j "$J" 2>/dev/null)" ] && T_QUEUE=$(since "$t")
  sleep 0.2
done
rc=0; wait "$SB" || rc=$?
[ "$rc" = 0 ] || die "sbatch --wait exited $rc (the highest exit code of the tasks)"
T_ARRAY=$(since "$t")
log "job $J done: sbatch --wait exit 0 after $T_ARRAY s (the queue empty after ${T_QUEUE:-?} s)"
for k in 0 1 2 3; do                  # the timeline, for the record
  echo "  task ${J}_$k: $(scontrol show job "${J}_$k" 2>/dev/null | grep -o 'Restarts=[0-9]*\|StartTime=[^ ]*\|EndTime=[^ ]*' | tr '\n' ' ')"
done

# The requeued task ran twice and the rerun resumed: it reused finished
# chunks and computed the rest (so the kill was mid-run).
out=slurm-${V}.out
grep -q "^task $VICTIM/4 restart 0 " "$out" || die "$out: no first run of task $V"
grep -q "^task $VICTIM/4 restart 1 .*--resume" "$out" || die "$out: task $V was not rerun with --resume"
line=$(grep -- "--resume run-$VICTIM: reused" "$out") || die "$out: the rerun did not report a resume"
reused=$(echo "$line" | sed -n 's/.*reused \([0-9]*\) finished chunks.*/\1/p')
computed=$(echo "$line" | sed -n 's/.*computed \([0-9]*\) (.*/\1/p')
[ "${reused:-0}" -ge 1 ] && [ "${computed:-0}" -ge 1 ] ||
  die "$out: expected a resume with reused >= 1 and computed >= 1 chunks: $line"
log "task $V resumed: $line"
sed 's/^/  | /' "$out"
for k in 0 1 2 3; do
  [ "$k" = "$VICTIM" ] && continue
  grep -q "^task $k/4 restart 0 " slurm-${J}_$k.out || die "slurm-${J}_$k.out: task $k did not run"
  ! grep -q -- "--resume" slurm-${J}_$k.out || die "task $k resumed, but only task $VICTIM was requeued"
done

# ------------------------------------------- merge, compare with unsharded --
t=$(now)
sdsweep merge --out summary.csv summary-{0,1,2,3}.csv
sdsweep merge --out samples.npy samples-{0,1,2,3}.npy
eval "$(sed -n '/^sweep=(/,/)$/p' "$ARRAY")"   # the array's own sweep flags
[ "${#sweep[@]}" -gt 0 ] || die "no sweep=(...) in $ARRAY"
unset RAYON_NUM_THREADS
sdsweep "${sweep[@]}" --summary reference-summary.csv --out reference-samples.npy 2> reference.err
T_REF=$(since "$t")
cmp summary.csv reference-summary.csv || die "merged summary.csv differs from the unsharded run"
cmp samples.npy reference-samples.npy || die "merged samples.npy differs from the unsharded run"
log "merged shards == unsharded run, byte for byte: summary.csv ($(wc -c < summary.csv) bytes), samples.npy ($(wc -c < samples.npy) bytes); merge + unsharded run $T_REF s"
log "wall time: $(since "$T0") s in all (job array with requeue $T_ARRAY s)"
