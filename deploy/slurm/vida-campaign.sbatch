#!/bin/bash
# One campaign in one Slurm allocation: the scheduler on the first node (where this script
# runs), one `vida worker` per task on every node through srun. Stages in the config (IDA
# included) run in the same allocation with the same workers.
#
#   sbatch --nodes=8 --ntasks-per-node=1 --cpus-per-task=32 vida-campaign.sbatch CONFIG DB [KEYS]
#
# KEYS (a folder as `vida keys` makes it: scheduler.key, scheduler.pub, worker.key and
# allowed/worker.pub; shared by the nodes) turns CURVE on; without it the scheduler listens
# --insecure on the allocation's network. VIDA (path of the binary, default `vida`) and
# VIDA_PORT (default 5555) may be set in the environment, and VIDA_SCHEDULER_ARGS and
# VIDA_WORKER_ARGS: more options for `vida scheduler` and `vida worker` (split on spaces). The job's exit code is the
# scheduler's: 0 when the campaign completed, 3 when it was interrupted (scancel, the time
# limit, preemption: Slurm's SIGTERM) with jobs pending. Every result is in DB then: submit the
# same command again to resume (the log says "interrupted, resumable"). 1: the run failed;
# 2: bad input, or DB is in use by another scheduler, or holds a campaign with other inputs.
#SBATCH --job-name=vida
#SBATCH --ntasks-per-node=1
#SBATCH --output=vida-%j.out
set -euo pipefail
config=${1:?usage: sbatch vida-campaign.sbatch CONFIG DB [KEYS]}
db=${2:?usage: sbatch vida-campaign.sbatch CONFIG DB [KEYS]}
keys=${3:-}
vida=${VIDA:-vida}
port=${VIDA_PORT:-5555}
head=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
threads=${SLURM_CPUS_PER_TASK:-1}
if [ -n "$keys" ]; then
  auth=(--keys "$keys")
  worker_auth=(--keys "$keys" --key-name worker)
else
  auth=(--insecure)
  worker_auth=()
fi
bind="tcp://0.0.0.0:$port"
if [ "$SLURM_JOB_NUM_NODES" = "1" ]; then bind="tcp://127.0.0.1:$port"; head=127.0.0.1; auth=(); fi
log=$(mktemp)
read -r -a scheduler_args <<< "${VIDA_SCHEDULER_ARGS:-}"
read -r -a worker_args <<< "${VIDA_WORKER_ARGS:-}"
"$vida" scheduler "$config" --db "$db" --bind "$bind" "${auth[@]}" "${scheduler_args[@]}" --quiet > >(tee "$log") 2>&1 &
scheduler=$!
for _ in $(seq 600); do
  grep -q "listening on" "$log" && break
  kill -0 "$scheduler" 2>/dev/null || { wait "$scheduler"; exit $?; }
  sleep 0.1
done
# One worker per task; they leave when the scheduler says the campaign is complete.
srun --ntasks="$SLURM_NTASKS" --cpus-per-task="$threads" --kill-on-bad-exit=0 \
  "$vida" worker --connect "tcp://$head:$port" --threads "$threads" "${worker_auth[@]}" "${worker_args[@]}" &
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
