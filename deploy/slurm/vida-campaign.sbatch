#!/bin/bash
# One campaign in one Slurm allocation: the scheduler on the first node (where this script
# runs), one `vida worker` per task on every node through srun. Stages in the config (IDA
# included) run in the same allocation with the same workers.
#
#   sbatch --nodes=8 --ntasks-per-node=1 --cpus-per-task=32 vida-campaign.sbatch CONFIG DB [KEYS]
#
# CURVE is always on. KEYS (default: DB.keys, beside the database) is a folder as `vida keys`
# makes it: scheduler.key, scheduler.pub, worker.key and allowed/worker.pub. Whatever is missing
# there is made by this script (vida keys generate/allow) before the scheduler starts, so a
# first submission needs no keys and a resubmission reuses them. The folder must be on a file
# system every node sees (as CONFIG and DB are). VIDA_INSECURE=1 turns CURVE off instead (the
# scheduler then listens --insecure on the allocation's network: anyone there can join).
#
# Environment (sbatch passes the submitting shell's environment on):
#   VIDA             the vida binary (default: `vida` on PATH)
#   VIDA_ENV         a file sourced first, on the first node, before anything else runs: `module
#                    load ...`, a virtualenv, PATH. srun hands the resulting environment on to
#                    the workers.
#   VIDA_PORT        the scheduler's TCP port (default: 10000 + SLURM_JOB_ID % 22000, so two
#                    campaigns that share a node do not collide; below Linux's ephemeral ports)
#   VIDA_IDLE_EXIT   seconds a worker waits without hearing from its scheduler before it exits
#                    (default 300: a worker whose scheduler died leaves instead of holding the
#                    allocation); passed as `vida worker --idle-exit`
#   VIDA_SCHEDULER_ARGS, VIDA_WORKER_ARGS   more options for `vida scheduler` and `vida worker`
#                    (split on spaces)
#
# The job's exit code is the scheduler's: 0 when the campaign completed, 3 when it was
# interrupted (scancel, the time limit, preemption: Slurm's SIGTERM) with jobs pending. Every
# result is in DB then: submit the same command again to resume (the log says "interrupted,
# resumable"). 1: the run failed; 2: bad input (this script's too: a missing VIDA_ENV file, keys
# that cannot be made), or DB is in use by another scheduler, or holds a campaign with other
# inputs.
#
# Resources. The lines below with two #s are placeholders Slurm ignores: the values are your
# site's (ask its documentation or `sacctmgr show assoc user=$USER`). Remove one # and fill it
# in, or give the option to sbatch on the command line (which wins over #SBATCH lines).
#SBATCH --job-name=vida
#SBATCH --ntasks-per-node=1
#SBATCH --output=vida-%j.out
##SBATCH --time=12:00:00          # wall time; at the limit the campaign stops resumable (exit 3)
##SBATCH --account=MY_PROJECT     # the project the hours are billed to
##SBATCH --partition=MY_PARTITION # the queue: `sinfo -s` lists them
##SBATCH --mem=4G                 # per node; a worker needs ~50 MB per thread, the scheduler ~200 MB
##SBATCH --signal=TERM@120        # Slurm's SIGTERM 2 min before the limit (it is sent at the limit otherwise)
set -euo pipefail
usage="usage: sbatch vida-campaign.sbatch CONFIG DB [KEYS]"
config=${1:?$usage}
db=${2:?$usage}
keys=${3:-$db.keys}
fail() {
  echo "vida-campaign.sbatch: $*" >&2
  exit 2
}
if [ -n "${VIDA_ENV:-}" ]; then
  [ -f "$VIDA_ENV" ] && [ -r "$VIDA_ENV" ] || fail "VIDA_ENV=$VIDA_ENV: no such readable file"
  # Module scripts read unset variables and return non-zero on warnings: not under set -eu.
  set +eu
  # shellcheck disable=SC1090
  source "$VIDA_ENV"
  status=$?
  set -eu
  # A non-zero status is often only the last test in the file: said, not fatal (a failed
  # `module load` shows as a missing vida below).
  [ "$status" -eq 0 ] || echo "vida-campaign.sbatch: warning: sourcing VIDA_ENV=$VIDA_ENV returned $status" >&2
fi
vida=${VIDA:-vida}
command -v "$vida" > /dev/null || fail "VIDA=$vida: no such program (set VIDA, or PATH in VIDA_ENV)"
job=${SLURM_JOB_ID:?not inside a Slurm job: submit this script with sbatch}
port=${VIDA_PORT:-$((10000 + job % 22000))}
threads=${SLURM_CPUS_PER_TASK:-1}

# Where the workers reach the scheduler: one node, loopback; several, the first node's address
# as Slurm knows it (its NodeAddr, which is its name unless the site set an address).
head=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
if [ "$SLURM_JOB_NUM_NODES" = "1" ]; then
  bind="tcp://127.0.0.1:$port"
  connect="tcp://127.0.0.1:$port"
else
  addr=$(scontrol show node "$head" | grep -o 'NodeAddr=[^ ]*' | head -n 1 | cut -d= -f2)
  bind="tcp://0.0.0.0:$port"
  connect="tcp://${addr:-$head}:$port"
fi

# One decision for both ends: the scheduler and its workers use CURVE or neither does.
if [ "${VIDA_INSECURE:-0}" = "1" ]; then
  scheduler_auth=(--insecure)
  worker_auth=()
else
  # The keys, made where missing (an existing file is never replaced).
  if [ ! -f "$keys/scheduler.key" ]; then
    "$vida" keys generate --dir "$keys" --name scheduler > /dev/null || fail "KEYS=$keys: cannot make scheduler.key"
  fi
  if [ ! -f "$keys/worker.key" ]; then
    "$vida" keys generate --dir "$keys" --name worker > /dev/null || fail "KEYS=$keys: cannot make worker.key"
  fi
  if [ ! -f "$keys/allowed/worker.pub" ]; then
    "$vida" keys allow --dir "$keys" "$keys/worker.pub" > /dev/null || fail "KEYS=$keys: cannot allow worker.pub"
  fi
  scheduler_auth=(--keys "$keys")
  worker_auth=(--keys "$keys" --key-name worker)
fi
# (the help read whole first: with pipefail, `| grep -q` could see vida's SIGPIPE)
idle=(--idle-exit "${VIDA_IDLE_EXIT:-300}")

log=$(mktemp)
read -r -a scheduler_args <<< "${VIDA_SCHEDULER_ARGS:-}"
read -r -a worker_args <<< "${VIDA_WORKER_ARGS:-}"
"$vida" scheduler "$config" --db "$db" --bind "$bind" "${scheduler_auth[@]}" "${scheduler_args[@]}" --quiet > >(tee "$log") 2>&1 &
scheduler=$!
for _ in $(seq 600); do
  grep -q "listening on" "$log" && break
  kill -0 "$scheduler" 2>/dev/null || { wait "$scheduler"; exit $?; }
  sleep 0.1
done
# One worker per task; they leave when the scheduler says the campaign is complete.
srun --ntasks="$SLURM_NTASKS" --cpus-per-task="$threads" --kill-on-bad-exit=0 \
  "$vida" worker --connect "$connect" --threads "$threads" "${worker_auth[@]}" "${idle[@]}" "${worker_args[@]}" &
workers=$!
set +e
# A SIGTERM to this script (scancel --batch, preemption) goes on to the scheduler, which stores
# what it has and exits 3; `wait` returns early on a trapped signal, so wait until it is gone.
trap 'kill -TERM "$scheduler" 2>/dev/null' TERM INT
while :; do
  wait "$scheduler"
  code=$?
  kill -0 "$scheduler" 2>/dev/null || break
done
# Complete: the scheduler said BYE and the workers are leaving. Otherwise nobody will: drain them.
[ "$code" -eq 0 ] || kill -TERM "$workers" 2>/dev/null
wait "$workers"
rm -f "$log"
if [ "$code" -eq 3 ]; then
  echo "vida: campaign interrupted, resumable: every result so far is in $db; submit the same command again to resume" >&2
fi
exit $code
