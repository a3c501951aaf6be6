#!/usr/bin/env bash
# The workflow on a real SLURM: a single-node cluster on this machine, local vs SLURM.
#
#   bash tests/slurm/run_slurm_test.sh        (or: make test-slurm)
#
# What it does (needs root and apt-get; otherwise it prints why it skips and exits 0):
#  1. installs Debian's slurm-wlm and munge (apt-get update once, noninteractive) and
#     creates a munge key if there is none;
#  2. writes a minimal single-node /etc/slurm/slurm.conf (this host, CPUs=2, memory from
#     free -m minus headroom, select/cons_tres, proctrack/linuxproc, task/none, no cgroups,
#     no accounting database; pid files, state and spool under a temp dir);
#  3. starts munged (unless a munged already answers), slurmctld and slurmd as background
#     daemons, records their PIDs, and waits until sinfo shows the node idle;
#  4. runs the default target of config/test.yaml + config/sweep_test.yaml (the chain and
#     a tiny 2 x 2 sweep: four sweep_point jobs and their gathered table) twice in two
#     temp dirs: locally
#     (--cores 2) and through snakemake-executor-plugin-slurm (--profile
#     workflow/profiles/slurm --jobs 2, job status from squeue: there is no sacct without
#     an accounting database);
#  5. compares the numeric outputs (tests/slurm/compare_results.py: measurements and step
#     tables, summary/sidecar JSON energies and volumes, SH coefficients of every .shp3,
#     VTK points and fields; floats within 1e-9 relative, timings skipped) and prints one
#     PASS/FAIL line;
#  6. on exit (trap) stops the daemons it started, by their PIDs, and restores
#     /etc/slurm/slurm.conf as it was (the packages stay installed).
#
# NOTE: issue 6 asks for the symmetry study of config/test.yaml; that rule does not exist
# yet (workflow/rules/analysis.smk is not wired into the Snakefile). This runs instead the
# test config's default target, the end-to-end chain that exists: synthetic embryo ->
# reconstruct -> measure/plot -> simulate (vf, meso) -> steps table/figures -> VTK export.
#
# Environment: KEEP=1 keeps the temp dir (daemon logs, both runs) for inspection.
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
PY="${PYTHON:-$ROOT/.venv/bin/python}"
T0=$(date +%s)
say() { echo "test-slurm: $*"; }

# ---------------------------------------------------------------------------- skip?
if [ "$(id -u)" -ne 0 ]; then
  say "SKIP: needs root (installs slurm-wlm/munge, writes /etc/slurm/slurm.conf, starts daemons)"
  exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
  say "SKIP: no apt-get (the test installs Debian's slurm-wlm and munge)"
  exit 0
fi
if [ ! -x "$PY" ]; then
  say "FAIL: no python at $PY (run make install first)"
  exit 1
fi
for d in slurmctld slurmd; do
  if pgrep -x "$d" >/dev/null 2>&1; then
    say "FAIL: a $d is already running on this machine (pid $(pgrep -x "$d" | tr '\n' ' '));" \
      "this test starts its own single-node cluster and does not touch another's daemons"
    exit 1
  fi
done

# ---------------------------------------------------------------------------- install
export DEBIAN_FRONTEND=noninteractive
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
  || ! command -v munged >/dev/null || ! command -v sbatch >/dev/null; then
  say "installing slurm-wlm and munge (apt-get)"
  apt-get update -qq >/dev/null || { say "FAIL: apt-get update failed"; exit 1; }
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null \
    || { say "FAIL: apt-get install slurm-wlm munge failed"; exit 1; }
fi
if ! "$PY" -c "import snakemake_executor_plugin_slurm" 2>/dev/null; then
  say "installing snakemake-executor-plugin-slurm into $(dirname "$(dirname "$PY")")"
  "$PY" -m pip install --quiet snakemake-executor-plugin-slurm \
    || { say "FAIL: pip install snakemake-executor-plugin-slurm failed"; exit 1; }
fi
if [ ! -s /etc/munge/munge.key ]; then
  say "creating /etc/munge/munge.key"
  install -d -o munge -g munge -m 0700 /etc/munge
  if command -v mungekey >/dev/null; then
    mungekey --create --keyfile=/etc/munge/munge.key
  else
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
  fi
  chown munge:munge /etc/munge/munge.key
  chmod 0400 /etc/munge/munge.key
fi

# ---------------------------------------------------------------------------- clean-up
WORK="$(mktemp -d /tmp/spharm-slurm.XXXXXX)"
chmod 0755 "$WORK"
CONF=/etc/slurm/slurm.conf
BACKUP=""
PIDS=()          # "name:pid" of every daemon this script started
CHILD=""         # the snakemake run in progress
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if [ -n "$CHILD" ] && kill -0 "$CHILD" 2>/dev/null; then
    kill -TERM "$CHILD" 2>/dev/null   # snakemake cancels its SLURM jobs
    for _ in $(seq 100); do kill -0 "$CHILD" 2>/dev/null || break; sleep 0.2; done
    kill -0 "$CHILD" 2>/dev/null && kill -KILL "$CHILD" 2>/dev/null
    say "stopped the snakemake run (pid $CHILD)"
  fi
  # jobs left on the cluster this script started (an interrupted run) are ours to cancel
  if [[ " ${PIDS[*]} " == *" slurmctld:"* ]]; then
    squeue -h -o %i 2>/dev/null | xargs -r scancel 2>/dev/null || true
    for _ in $(seq 60); do [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.5; done
  fi
  # stop in reverse order of starting: slurmd, slurmctld, munged
  for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
    local name="${PIDS[$i]%%:*}" pid="${PIDS[$i]##*:}"
    if kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid" 2>/dev/null
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
      if kill -0 "$pid" 2>/dev/null; then kill -KILL "$pid" 2>/dev/null; fi
      say "stopped $name (pid $pid)"
    fi
  done
  if [ -n "$BACKUP" ]; then
    mv -f "$BACKUP" "$CONF"
  elif grep -q "spharm-mech test-slurm" "$CONF" 2>/dev/null; then
    rm -f "$CONF"
  fi
  if [ "${KEEP:-0}" = 1 ]; then
    say "kept $WORK"
  else
    rm -rf "$WORK"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# ---------------------------------------------------------------------------- slurm.conf
HOST="$(hostname -s)"
MEM_TOTAL=$(free -m | awk '/^Mem:/ {print $2}')
HEADROOM=$((MEM_TOTAL / 10 > 1024 ? MEM_TOTAL / 10 : 1024))
REALMEM=$((MEM_TOTAL - HEADROOM))
if [ "$REALMEM" -lt 4500 ]; then
  say "FAIL: $MEM_TOTAL MB of memory; the simulate rules ask for 4000 MB"
  exit 1
fi
mkdir -p "$WORK/state" "$WORK/spool" /etc/slurm
if [ -e "$CONF" ] && ! grep -q "spharm-mech test-slurm" "$CONF"; then
  BACKUP="$WORK/slurm.conf.orig"
  cp -p "$CONF" "$BACKUP"
fi
cat >"$CONF" <<EOF
# spharm-mech test-slurm: single-node cluster of tests/slurm/run_slurm_test.sh
# (written for one run; removed or restored by the script when it exits)
ClusterName=spharmtest
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SlurmdParameters=config_overrides
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
# squeue is the job-status source (no accounting DB): keep finished jobs visible
MinJobAge=900
InactiveLimit=0
KillWait=10
SlurmctldTimeout=60
SlurmdTimeout=60
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=2 RealMemory=$REALMEM State=UNKNOWN
PartitionName=main Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
say "wrote $CONF (node $HOST, CPUs=2, RealMemory=$REALMEM MB; state in $WORK)"

# ---------------------------------------------------------------------------- daemons
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  say "munged already running: using it"
else
  install -d -o munge -g munge -m 0755 /run/munge
  install -d -o munge -g munge -m 0700 "$WORK/munge"
  setpriv --reuid=munge --regid=munge --init-groups \
    munged --foreground --log-file="$WORK/munge/munged.log" \
    --pid-file="$WORK/munge/munged.pid" >"$WORK/munged.out" 2>&1 &
  PIDS+=("munged:$!")
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.2; done
  if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    say "FAIL: munged does not answer"; cat "$WORK/munged.out" "$WORK/munge/munged.log" 2>/dev/null
    exit 1
  fi
  say "started munged (pid ${PIDS[-1]##*:})"
fi
slurmctld -D -vvv -i >"$WORK/slurmctld.out" 2>&1 &
PIDS+=("slurmctld:$!")
say "started slurmctld (pid $!)"
for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q "is UP" && break; sleep 0.2; done
slurmd -D -vvv >"$WORK/slurmd.out" 2>&1 &
PIDS+=("slurmd:$!")
say "started slurmd (pid $!)"
state=""
for _ in $(seq 120); do
  state="$(sinfo -h -N -n "$HOST" -o '%T' 2>/dev/null | head -1)"
  [ "$state" = idle ] && break
  sleep 0.5
done
if [ "$state" != idle ]; then
  say "FAIL: node $HOST is '${state:-unknown}', not idle, after 60 s"
  sinfo -N -l 2>&1; scontrol show node "$HOST" 2>&1 | grep -i -E "state|reason"
  tail -20 "$WORK/slurmctld.log" "$WORK/slurmd.log" 2>/dev/null
  exit 1
fi
say "node $HOST idle: $(sinfo -h -o '%P %D %c CPUs %m MB' | head -1)"

# ---------------------------------------------------------------------------- the runs
# Both runs use one snapshot of the workflow, its config and the package (PYTHONPATH
# shadows the editable install, SLURM jobs inherit it), so that a commit landing in the
# checkout between the two runs cannot make them differ.
SRC="$WORK/src"
mkdir -p "$SRC"
cp -r "$ROOT/Snakefile" "$ROOT/workflow" "$ROOT/config" "$ROOT/spharm_mech" "$SRC/"
find "$SRC" -name __pycache__ -prune -exec rm -rf {} +
export PYTHONPATH="$SRC${PYTHONPATH:+:$PYTHONPATH}"
case "$(cd "$WORK" && "$PY" -c 'import spharm_mech; print(spharm_mech.__file__)')" in
  "$SRC"/*) ;;
  *) say "FAIL: the package snapshot in $SRC does not shadow the installed spharm_mech"; exit 1 ;;
esac
smk() {  # smk WORKDIR LOG ARGS...: the test config's default target in WORKDIR
  local dir="$1" log="$2"; shift 2
  mkdir -p "$dir"
  cp -r "$SRC/config" "$dir/config"
  # in the background + wait, so that a TERM/INT to this script is handled at once
  (cd "$dir" && exec "$PY" -m snakemake --snakefile "$SRC/Snakefile" --directory "$dir" \
    --configfile "$SRC/config/test.yaml" "$SRC/config/sweep_test.yaml" "$@") >"$log" 2>&1 &
  CHILD=$!
  wait "$CHILD"
  local rc=$?
  CHILD=""
  return "$rc"
}
t=$(date +%s)
if ! smk "$WORK/local" "$WORK/local.log" --cores 2; then
  say "FAIL: the local run failed"; tail -40 "$WORK/local.log"; exit 1
fi
T_LOCAL=$(($(date +%s) - t))
say "local run (--cores 2): ${T_LOCAL} s"
t=$(date +%s)
if ! smk "$WORK/slurm" "$WORK/slurm.log" --profile "$SRC/workflow/profiles/slurm" --jobs 2 \
  --slurm-status-command squeue --slurm-no-account \
  --slurm-init-seconds-before-status-checks 2; then
  say "FAIL: the SLURM run failed"; tail -60 "$WORK/slurm.log"
  find "$WORK/slurm/.snakemake/slurm_logs" -name '*.log' -exec tail -20 {} + 2>/dev/null | tail -60
  tail -20 "$WORK/slurmctld.log"
  exit 1
fi
T_SLURM=$(($(date +%s) - t))
N_JOBS=$(grep -c "Job .* has been submitted with SLURM jobid" "$WORK/slurm.log")
say "SLURM run (--executor slurm --jobs 2): ${T_SLURM} s, $N_JOBS jobs submitted via sbatch"
if [ "$N_JOBS" -lt 10 ]; then
  say "FAIL: expected the jobs to go through sbatch"; tail -40 "$WORK/slurm.log"; exit 1
fi
# the cluster's own record (finished jobs stay in slurmctld for MinJobAge): every job
# COMPLETED, and each rule's threads/mem_mb/runtime reached sbatch
if ! scontrol -o show job | "$PY" "$ROOT/tests/slurm/check_jobs.py" "$N_JOBS" \
  | sed 's/^/test-slurm: /'; then
  say "FAIL: the SLURM jobs are not as submitted (see JOB PROBLEM lines)"; exit 1
fi

# ---------------------------------------------------------------------------- compare
"$PY" "$ROOT/tests/slurm/compare_results.py" "$WORK/local/results" "$WORK/slurm/results" \
  --rtol 1e-9 | sed 's/^/test-slurm: /'
rc=${PIPESTATUS[0]}
# the sweep went through SLURM as one job per point, and its table equals the local one
# (compare_results.py compared every CSV above; this names the sweep's explicitly)
SWEEP=synthetic/sweep/tiny/table.csv
N_POINTS=$(grep -c "rule sweep_point:" "$WORK/slurm.log")
if ! "$PY" - "$WORK/local/results/$SWEEP" "$WORK/slurm/results/$SWEEP" <<'PYEOF'
import sys

import pandas as pd

a, b = (pd.read_csv(p) for p in sys.argv[1:3])
keep = [c for c in a.columns if "time" not in c]
pd.testing.assert_frame_equal(a[keep], b[keep], check_exact=False, rtol=1e-9)
assert a["point"].nunique() >= 4, a["point"].nunique()
print(f"sweep table: {a['point'].nunique()} points, {len(a)} rows, equal")
PYEOF
then
  say "FAIL: the sweep tables of the local and SLURM runs differ"; rc=1
elif [ "$N_POINTS" -lt 4 ]; then
  say "FAIL: $N_POINTS sweep_point jobs went through SLURM, expected 4"; rc=1
else
  say "sweep: $N_POINTS sweep_point jobs through SLURM, table equal to the local run's"
fi
TOTAL=$(($(date +%s) - T0))
if [ "$rc" -eq 0 ]; then
  say "PASS: local and SLURM runs of config/test.yaml agree (local ${T_LOCAL} s, SLURM ${T_SLURM} s, $N_JOBS sbatch jobs, total ${TOTAL} s)"
else
  say "FAIL: local and SLURM outputs differ (see DIFF lines above; total ${TOTAL} s)"
fi
exit "$rc"
