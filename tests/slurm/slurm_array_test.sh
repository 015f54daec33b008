#!/usr/bin/env bash
# The Slurm recipe of docs/TUNING.md on a real, single-node Slurm (issue #20):
#   1. starts munged, slurmctld and slurmd on this machine from a generated slurm.conf in a scratch folder;
#   2. submits docs/slurm/tune_array.sh on a two-start job as an array of three tasks (one more than the
#      starts: that shard is empty and must succeed, or the dependent merge would wait for ever);
#   3. requeues task 1 while it runs (its second life must continue its journal);
#   4. runs the merge as a job that depends on the array (afterok);
#   5. checks that the merged best equals a single-machine run of the same job bit for bit.
# Every daemon it started is stopped by its PID on exit, failed or not.
#
# usage: slurm_array_test.sh FLEXARM_BINARY SOURCE_DIR
# Exit 77 (ctest: skipped) when not root or when slurm-wlm / munge are not installed.
set -euo pipefail

FLEXARM=${1:?usage: slurm_array_test.sh FLEXARM_BINARY SOURCE_DIR}
SRC=${2:?usage: slurm_array_test.sh FLEXARM_BINARY SOURCE_DIR}
FLEXARM=$(readlink -f "$FLEXARM")
SRC=$(readlink -f "$SRC")

skip() { echo "SKIPPED: $*"; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "the Slurm test starts munged, slurmctld and slurmd: run it as root"
for b in munged slurmctld slurmd sbatch scontrol squeue scancel; do
  command -v "$b" > /dev/null || skip "$b not found: install slurm-wlm and munge (scripts/install-deps.sh does)"
done

T0=$(date +%s.%N)
elapsed() { awk -v a="$T0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }
log() { echo "[$(elapsed) s] $*"; }

S=$(mktemp -d /tmp/flexarm-slurm.XXXXXX)
chmod 755 "$S"  # munged wants its socket directory searchable by all
PIDS=()
cleanup() {
  local rc=$?
  set +e
  if [ -f "$S/slurmctld.up" ]; then  # cancel what is left and let the job steps end before slurmd does
    scancel --quiet $(squeue -h -o %A 2> /dev/null) 2> /dev/null
    for _ in $(seq 100); do [ -z "$(squeue -h -o %A 2> /dev/null)" ] && break; sleep 0.2; done
  fi
  for ((k = ${#PIDS[@]} - 1; k >= 0; k--)); do kill "${PIDS[k]}" 2> /dev/null; done
  for p in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$p" 2> /dev/null
    wait "$p" 2> /dev/null
  done
  # Job steps (slurmstepd) detach from slurmd; ours are those running in $S (where slurmd started).
  cd /
  for d in /proc/[0-9]*; do
    [ "${d#/proc/}" = "$$" ] && continue
    case "$(readlink "$d/cwd" 2> /dev/null)" in "$S" | "$S/"*) kill -9 "${d#/proc/}" 2> /dev/null ;; esac
  done
  if [ $rc -ne 0 ] && [ $rc -ne 77 ]; then
    echo "--- FAILED ($rc); logs:"
    for f in "$S"/*.log "$S"/work/logs/* "$S"/work/*.out; do
      [ -f "$f" ] && { echo "=== $f"; tail -n 30 "$f"; }
    done
  fi
  rm -rf "$S"
  exit $rc
}
trap cleanup EXIT
trap 'exit 1' INT TERM

wait_for() {  # wait_for SECONDS DESCRIPTION COMMAND...
  local limit=$1 what=$2
  shift 2
  local end=$(($(date +%s) + limit))
  until "$@"; do
    [ "$(date +%s)" -lt "$end" ] || { echo "timed out after ${limit} s waiting for $what"; return 1; }
    sleep 0.2
  done
}

# --- munge: our own key and socket ------------------------------------------------------------------
head -c 1024 /dev/urandom > "$S/munge.key"
chmod 400 "$S/munge.key"
munged -F --force --socket="$S/munge.socket" --key-file="$S/munge.key" --pid-file="$S/munged.pid" \
  --log-file="$S/munged.log" --seed-file="$S/munged.seed" > "$S/munged.out" 2>&1 &
PIDS+=($!)
wait_for 20 "munged's socket" test -S "$S/munge.socket"

# --- slurm.conf for one node ------------------------------------------------------------------------
HOST=$(hostname -s)
PORT=$((20000 + RANDOM % 20000))
mkdir -p "$S/state" "$S/spool" "$S/work/logs"
NODE=$(slurmd -C | head -n 1)
case "$NODE" in NodeName=*) ;; *) echo "slurmd -C printed no node line: $NODE"; exit 1 ;; esac
cat > "$S/slurm.conf" << EOF
ClusterName=flexarmtest
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
# cred_expire: how long a requeued job waits before it may start again (Slurm's default, 120 s, is
# there so that slurmd has forgotten the revoked credential of the killed launch).
AuthInfo=socket=$S/munge.socket,cred_expire=5
CredType=cred/munge
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/slurmctld.log
SlurmdLogFile=$S/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
JobRequeue=1
MinJobAge=600
KillWait=5
$NODE NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$S/slurm.conf
(cd "$S" && exec slurmctld -D -c -f "$SLURM_CONF" > "$S/slurmctld.out" 2>&1) &
PIDS+=($!)
ctld_up() { scontrol ping > /dev/null 2>&1; }
wait_for 30 "slurmctld" ctld_up
touch "$S/slurmctld.up"
(cd "$S" && exec slurmd -D -f "$SLURM_CONF" > "$S/slurmd.out" 2>&1) &
PIDS+=($!)
node_idle() { sinfo -h -N -o %t 2> /dev/null | grep -q idle; }
wait_for 60 "the node to be idle" node_idle
log "single-node Slurm up: $(sinfo -h -N -o '%N %c CPUs %t')"

# --- the job: two starts, three array tasks ---------------------------------------------------------
sed -e 's/^search: .*/search: {algorithm: LN_BOBYQA, max_evaluations: 40, xtol_rel: 1.0e-12, starts: 2}/' \
  "$SRC/problems/tune/rigid_ct_lqr.yaml" > "$S/rigid_ct_lqr.yaml"
grep -q "starts: 2" "$S/rigid_ct_lqr.yaml" || { echo "could not set the job's search"; exit 1; }
cd "$S/work"
export PATH=$(dirname "$FLEXARM"):$PATH
[ "$(command -v flexarm)" = "$FLEXARM" ] || { echo "flexarm on PATH is not $FLEXARM"; exit 1; }

log "single-machine reference run"
flexarm tune "$S/rigid_ct_lqr.yaml" --threads 2 --progress none --no-plots --out "$S/single" > "$S/single.out"

JID=$(JOB="$S/rigid_ct_lqr.yaml" sbatch --parsable --array=0-2 --cpus-per-task=1 --time=00:20:00 "$SRC/docs/slurm/tune_array.sh")
JID=${JID%%;*}
log "array job $JID submitted (3 tasks, 2 starts)"
job_state() { scontrol show job "$1" 2> /dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
SHARD1=results/rigid_ct_lqr-shard1of3
journal_started() { [ -f "$SHARD1/journal.jsonl" ] && [ "$(wc -l < "$SHARD1/journal.jsonl")" -ge 5 ]; }
wait_for 120 "task 1 to journal 5 evaluations" journal_started
[ ! -f "$SHARD1/summary.json" ] || { echo "task 1 finished before it could be requeued: make the job longer"; exit 1; }
BEFORE=$(wc -l < "$SHARD1/journal.jsonl")
scontrol requeue "${JID}_1"
log "task 1 requeued mid-run with $BEFORE journal lines"

MID=$(sbatch --parsable --dependency=afterok:"$JID" --output="$S/work/merge.out" \
  --wrap "flexarm merge results/rigid_ct_lqr-shard*of3 --no-plots --out results/merged")
MID=${MID%%;*}
log "merge job $MID submitted (afterok:$JID)"
merge_done() {
  local st
  st=$(job_state "$MID")
  case "$st" in
    COMPLETED) return 0 ;;
    FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) echo "merge job $MID ended $st"; exit 1 ;;
  esac
  if scontrol show job "$MID" | grep -q 'Reason=DependencyNeverSatisfied'; then
    echo "merge job $MID: DependencyNeverSatisfied (an array task failed)"; exit 1
  fi
  return 1
}
wait_for 400 "the merge job" merge_done
log "merge job completed"
for j in "${JID}_0" "${JID}_1" "${JID}_2" "$MID"; do
  echo "  job $j: $(scontrol show job "$j" | grep -o 'Restarts=[0-9]*\|StartTime=[^ ]*\|EndTime=[^ ]*' | tr '\n' ' ')"
done

# --- the checks -------------------------------------------------------------------------------------
fail() { echo "FAIL: $*"; exit 1; }
for i in 0 1 2; do
  st=$(job_state "${JID}_$i")
  [ "$st" = COMPLETED ] || fail "array task $i is $st"
done
grep -q "resuming results/rigid_ct_lqr-shard1of3" logs/flexarm-tune-"${JID}"_1.out ||
  fail "task 1's log does not say it resumed its journal"
log "task 1's second life: $(grep -o 'resuming [^:]*: [0-9]* journaled evaluation(s)' logs/flexarm-tune-"${JID}"_1.out)"
grep -q "no starts in this shard" logs/flexarm-tune-"${JID}"_2.out || fail "task 2's log does not say it was empty"
grep -q "shard 2/3 (results/rigid_ct_lqr-shard2of3) held no starts" merge.out || fail "merge does not list the empty shard"
grep -q "shard 1/3 (results/rigid_ct_lqr-shard1of3) held 1 start(s): 1" merge.out || fail "merge does not list shard 1"

# Bit for bit: summary.json prints every double with 17 significant digits.
block() { sed -n "/^  \"$2\": {/,/^  }/p" "$1"; }
line() { grep "^  \"$2\":" "$1"; }
for f in best; do
  [ -n "$(block "$S/single/summary.json" $f)" ] || fail "no \"$f\" in the single run's summary"
  [ "$(block "$S/single/summary.json" $f)" = "$(block results/merged/summary.json $f)" ] || {
    diff <(block "$S/single/summary.json" $f) <(block results/merged/summary.json $f); fail "merged $f differs"; }
done
for f in value objective evaluations; do
  [ "$(line "$S/single/summary.json" $f)" = "$(line results/merged/summary.json $f)" ] ||
    fail "merged $f differs: $(line "$S/single/summary.json" $f) vs $(line results/merged/summary.json $f)"
done
[ "$(line results/merged/summary.json simulated)" = '  "simulated": 0,' ] || fail "the merge simulated"
log "merged best equals the single-machine run bit for bit: $(line results/merged/summary.json value)"
echo "PASSED"
