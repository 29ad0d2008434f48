#!/bin/bash
# Workers for a long-lived scheduler that runs outside Slurm (a workstation or a service, see
# deploy/systemd): each array task is one worker on its own node, joining and leaving as the
# cluster allows. More tasks add workers to a running campaign; scancel drains them (SIGTERM:
# unstarted jobs are handed back, the others finished).
#
#   sbatch --array=0-15 --cpus-per-task=32 vida-workers.sbatch tcp://scheduler-host:5555 [KEYS]
#
# KEYS holds scheduler.pub and this worker's worker.key (allowed on the scheduler).
# VIDA (the binary, default `vida`), VIDA_KEY_NAME and VIDA_WORKER_ARGS (more `vida worker`
# options, split on spaces) may be set in the environment.
#SBATCH --job-name=vida-workers
#SBATCH --ntasks=1
#SBATCH --signal=TERM@120
#SBATCH --output=vida-workers-%A_%a.out
set -euo pipefail
endpoint=${1:?usage: sbatch --array=0-N vida-workers.sbatch ENDPOINT [KEYS]}
keys=${2:-}
vida=${VIDA:-vida}
auth=()
read -r -a worker_args <<< "${VIDA_WORKER_ARGS:-}"
[ -n "$keys" ] && auth=(--keys "$keys" --key-name "${VIDA_KEY_NAME:-worker}")
exec "$vida" worker --connect "$endpoint" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --name "$(hostname)-${SLURM_ARRAY_JOB_ID:-$SLURM_JOB_ID}-${SLURM_ARRAY_TASK_ID:-0}" "${auth[@]}" \
  "${worker_args[@]}"
