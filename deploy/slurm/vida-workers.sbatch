#!/bin/bash
# Workers for a long-lived scheduler that runs outside Slurm (a workstation or a service, see
# deploy/systemd): each array task is one worker on its own node, joining and leaving as the
# cluster allows. More tasks add workers to a running campaign; scancel drains them (SIGTERM:
# unstarted jobs are handed back, the others finished).
#
#   sbatch --array=0-15 --cpus-per-task=32 vida-workers.sbatch tcp://scheduler-host:5555 [KEYS]
#
# KEYS holds scheduler.pub and this worker's worker.key (allowed on the scheduler); without it
# the worker connects without CURVE (the scheduler must be --insecure).
#
# Environment (sbatch passes the submitting shell's environment on):
#   VIDA             the vida binary (default: `vida` on PATH)
#   VIDA_ENV         a file sourced first: `module load ...`, a virtualenv, PATH
#   VIDA_KEY_NAME    the key pair in KEYS (default worker: KEYS/worker.key)
#   VIDA_IDLE_EXIT   seconds without hearing from the scheduler before the worker exits and
#                    frees its node (default 300); passed as `vida worker --idle-exit`
#   VIDA_WORKER_ARGS more `vida worker` options (split on spaces)
#
# Resources: the lines with two #s are placeholders Slurm ignores (your site's values); remove
# one # and fill in, or pass the option to sbatch.
#SBATCH --job-name=vida-workers
#SBATCH --ntasks=1
#SBATCH --signal=TERM@120
#SBATCH --output=vida-workers-%A_%a.out
##SBATCH --time=12:00:00          # wall time; at the limit the worker drains (SIGTERM above)
##SBATCH --account=MY_PROJECT     # the project the hours are billed to
##SBATCH --partition=MY_PARTITION # the queue: `sinfo -s` lists them
##SBATCH --mem=2G                 # a worker needs ~50 MB per thread
set -euo pipefail
endpoint=${1:?usage: sbatch --array=0-N vida-workers.sbatch ENDPOINT [KEYS]}
keys=${2:-}
fail() {
  echo "vida-workers.sbatch: $*" >&2
  exit 2
}
if [ -n "${VIDA_ENV:-}" ]; then
  [ -f "$VIDA_ENV" ] && [ -r "$VIDA_ENV" ] || fail "VIDA_ENV=$VIDA_ENV: no such readable file"
  set +eu
  # shellcheck disable=SC1090
  source "$VIDA_ENV"
  status=$?
  set -eu
  # A non-zero status is often only the last test in the file: said, not fatal (a failed
  # `module load` shows as a missing vida below).
  [ "$status" -eq 0 ] || echo "vida-workers.sbatch: warning: sourcing VIDA_ENV=$VIDA_ENV returned $status" >&2
fi
vida=${VIDA:-vida}
command -v "$vida" > /dev/null || fail "VIDA=$vida: no such program (set VIDA, or PATH in VIDA_ENV)"
auth=()
read -r -a worker_args <<< "${VIDA_WORKER_ARGS:-}"
[ -n "$keys" ] && auth=(--keys "$keys" --key-name "${VIDA_KEY_NAME:-worker}")
# (the help read whole first: with pipefail, `| grep -q` could see vida's SIGPIPE)
idle=(--idle-exit "${VIDA_IDLE_EXIT:-300}")
exec "$vida" worker --connect "$endpoint" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --name "$(hostname)-${SLURM_ARRAY_JOB_ID:-$SLURM_JOB_ID}-${SLURM_ARRAY_TASK_ID:-0}" "${auth[@]}" \
  "${idle[@]}" "${worker_args[@]}"
