#!/usr/bin/env bash
# A one-node Slurm cluster on loopback (Debian's slurmctld, slurmd and munge, with a config
# written here), the deploy/slurm/vida-campaign.sbatch script submitted for configs/demo.yaml,
# and the campaign's database checked complete, CURVE on with the keys the script made. Then vida-workers.sbatch adds a worker to a
# scheduler running outside Slurm, and a campaign cancelled mid-way says it is resumable and
# completes when submitted again. Needs root. Usage: slurm_test.sh VIDA_BINARY SOURCE_DIR
set -euo pipefail
vida=$(readlink -f "$1")
src=$(readlink -f "$2")
tmp=$(mktemp -d /tmp/vida-slurm.XXXXXX)
chmod 755 "$tmp"
pids=()
cleanup() {
  # Jobs first (this test's own cluster: SLURM_CONF is its config), while slurmd can end their
  # steps; then the daemons.
  if [ -n "${SLURM_CONF:-}" ]; then
    scancel --user="$(id -un)" 2>/dev/null || true
    for _ in $(seq 50); do [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  for p in "${pids[@]:-}"; do kill "$p" 2>/dev/null || true; done
  sleep 0.5
  for p in "${pids[@]:-}"; do kill -9 "$p" 2>/dev/null || true; done
  [ -n "${VIDA_KEEP:-}" ] || rm -rf "$tmp"
}
trap cleanup EXIT
trap "exit 1" TERM INT
free_port() { python3 -c "import socket; s=socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])"; }

# munge: a key of our own and a private socket.
mungekey -c -k "$tmp/munge.key" 2>/dev/null || dd if=/dev/urandom of="$tmp/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$tmp/munge.key"
munged --force --key-file="$tmp/munge.key" --socket="$tmp/munge.sock" --pid-file="$tmp/munged.pid" \
  --log-file="$tmp/munged.log" --seed-file="$tmp/munge.seed"
pids+=("$(cat "$tmp/munged.pid")")

cport=$(free_port)
dport=$(free_port)
mkdir -p "$tmp/state" "$tmp/spool"
cat > "$tmp/slurm.conf" <<CONF
ClusterName=vidatest
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$cport
SlurmdPort=$dport
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge.sock
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
ReturnToService=2
MpiDefault=none
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP OverSubscribe=YES
CONF
printf "CgroupPlugin=autodetect\nIgnoreSystemd=yes\n" > "$tmp/cgroup.conf"
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -D -f "$tmp/slurm.conf" > "$tmp/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N localhost -f "$tmp/slurm.conf" > "$tmp/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do sinfo -h -o %T 2>/dev/null | grep -qE "idle|mixed" && break; sleep 0.2; done
if ! sinfo -h -o %T | grep -qE "idle|mixed"; then
  echo "the one-node cluster did not come up:"; sinfo || true; tail -20 "$tmp/slurmctld.log" "$tmp/slurmd.log" "$tmp/slurmd.out" 2>/dev/null || true
  echo "0 passed, 1 failed"; exit 1
fi

pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

# 1. The whole demo campaign (every stage) inside one allocation.
cd "$tmp"
job=$(VIDA="$vida" VIDA_PORT=$(free_port) sbatch --parsable --nodes=1 --ntasks=1 --cpus-per-task="$(nproc)" \
  --output="$tmp/campaign-%j.out" "$src/deploy/slurm/vida-campaign.sbatch" "$src/configs/demo.yaml" "$tmp/demo.db")
for _ in $(seq 600); do
  state=$(scontrol show job "$job" 2>/dev/null | grep -o "JobState=[A-Z]*" | cut -d= -f2)
  case "$state" in COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY) break ;; esac
  sleep 0.5
done
[ "$state" = "COMPLETED" ] && ok || { bad "campaign job ended $state"; cat "$tmp"/campaign-*.out; }
counts=$(python3 -c "
import sqlite3, sys
c = sqlite3.connect(sys.argv[1])
print(c.execute(\"SELECT count(*), sum(status = 'done') FROM jobs\").fetchone(),
      c.execute('SELECT count(*), count(DISTINCT job_seq) FROM results').fetchone(),
      c.execute('SELECT count(*) > 0 FROM design_choice WHERE decision IS NOT NULL').fetchone()[0],
      c.execute('PRAGMA integrity_check').fetchone()[0])" "$tmp/demo.db" 2>&1)
[ "$counts" = "(204, 204) (204, 204) 1 ok" ] && ok || bad "demo database: $counts"
# One node with a keys folder (here the one the script made beside the database): CURVE on both
# ends (the scheduler once dropped it on one node while its workers kept it, and hung).
grep -q "listening on tcp://127.0.0.1:[0-9]* (.*; CURVE)" "$tmp/campaign-$job.out" && [ -f "$tmp/demo.db.keys/worker.key" ] && ok ||
  { bad "one node: CURVE off or keys not made"; cat "$tmp/campaign-$job.out"; }

# 2. A scheduler outside Slurm, workers added by a job array.
zport=$(free_port)
model=$(python3 -c "import sys; print(open(sys.argv[1]).read().split('model:')[1].split('records:')[0])" "$src/configs/demo.yaml")
printf 'campaign: {name: outside}\nmodel:%s\nrecords:\n  synthetic: {count: 1, duration: 2}\ndesign: {type: benchmark, jobs: 40, work_s: 0.05}\nexecution: {heartbeat_s: 0.2, liveness: 10}\n' \
  "$model" > "$tmp/outside.yaml"
"$vida" scheduler --allow-test-jobs "$tmp/outside.yaml" --db "$tmp/outside.db" --bind "tcp://127.0.0.1:$zport" --quiet > "$tmp/outside.log" 2>&1 &
sched=$!
pids+=($sched)
arr=$(VIDA="$vida" VIDA_WORKER_ARGS=--allow-test-jobs sbatch --parsable --array=0-1 --cpus-per-task=1 --output="$tmp/workers-%A_%a.out" \
  "$src/deploy/slurm/vida-workers.sbatch" "tcp://127.0.0.1:$zport")
code=0
wait "$sched" || code=$?
[ "$code" -eq 0 ] && ok || bad "the outside scheduler exited $code"
done_n=$(python3 -c "import sqlite3,sys; print(sqlite3.connect(sys.argv[1]).execute(\"SELECT count(*) FROM jobs WHERE status='done'\").fetchone()[0])" "$tmp/outside.db")
[ "$done_n" = "40" ] && ok || bad "outside campaign: $done_n of 40 done"
workers=$(python3 -c "import sqlite3,sys; print(sqlite3.connect(sys.argv[1]).execute('SELECT count(*) FROM workers').fetchone()[0])" "$tmp/outside.db")
[ "$workers" -ge 1 ] && ok || bad "no array worker joined"
scancel "$arr" 2>/dev/null || true

# 3. A campaign cancelled mid-way (Slurm's SIGTERM) ends "interrupted, resumable" with its
# results stored; submitted again, it completes.
printf 'campaign: {name: halt}\nmodel:%s\nrecords:\n  synthetic: {count: 1, duration: 2}\ndesign: {type: benchmark, jobs: 400, work_s: 0.05}\nexecution: {heartbeat_s: 0.2, liveness: 10}\n' \
  "$model" > "$tmp/halt.yaml"
halt_done() { python3 -c "import sqlite3,sys; print(sqlite3.connect(sys.argv[1], timeout=10).execute('SELECT count(*) FROM results').fetchone()[0])" "$tmp/halt.db" 2>/dev/null || echo 0; }
job_state() { scontrol show job "$1" 2>/dev/null | grep -o "JobState=[A-Z]*" | cut -d= -f2; }
submit_halt() {
  VIDA="$vida" VIDA_SCHEDULER_ARGS=--allow-test-jobs VIDA_WORKER_ARGS=--allow-test-jobs VIDA_PORT=$(free_port) sbatch --parsable --nodes=1 --ntasks=1 --cpus-per-task=1 \
    --output="$tmp/halt-%j.out" "$src/deploy/slurm/vida-campaign.sbatch" "$tmp/halt.yaml" "$tmp/halt.db"
}
job=$(submit_halt)
for _ in $(seq 600); do [ "$(halt_done)" -ge 10 ] && break; sleep 0.1; done
scancel "$job"
for _ in $(seq 300); do grep -q "interrupted, resumable" "$tmp/halt-$job.out" 2>/dev/null && break; sleep 0.1; done
grep -q "interrupted, resumable" "$tmp/halt-$job.out" && ok || { bad "a cancelled campaign did not say it is resumable"; cat "$tmp/halt-$job.out"; }
stored=$(halt_done)
[ "$stored" -ge 10 ] && [ "$stored" -lt 400 ] && ok || bad "cancelled campaign: $stored of 400 stored"
# The cancelled scheduler is gone when its lock on halt.db is free.
for _ in $(seq 300); do flock -n "$tmp/halt.db" true && break; sleep 0.1; done
job=$(submit_halt)
for _ in $(seq 1200); do
  state=$(job_state "$job")
  case "$state" in COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY) break ;; esac
  sleep 0.5
done
[ "$state" = "COMPLETED" ] && [ "$(halt_done)" = "400" ] && ok || { bad "resumed campaign ended $state, $(halt_done) of 400"; cat "$tmp/halt-$job.out"; }
echo "slurm_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
