#!/usr/bin/env bash
# A two-node Slurm cluster on one machine: slurmctld in a "hub" network namespace holding a
# bridge, and two slurmd ("node1" 10.77.0.11, "node2" 10.77.0.12), each in its own network and
# UTS namespace joined to the bridge by a veth pair (made here, removed after; nothing touches
# the host's own network). One munged serves all three over its socket file; the file system is
# shared, as a cluster's is. Then:
#   1. vida-campaign.sbatch on both nodes for configs/demo.yaml (every stage), no KEYS given:
#      the script makes DB.keys, CURVE on, the port derived from the job id, the database
#      complete;
#   2. a test-job campaign on both nodes with KEYS named but absent (made by the script), vida
#      found through the VIDA_ENV hook only: both nodes' workers ran jobs;
#   3. vida-workers.sbatch, a job array with one task per node, joining a CURVE scheduler that
#      runs outside Slurm (in the hub);
#   4. an array worker whose scheduler was killed
#      leaves by itself and frees its node.
# Needs root. Usage: slurm_two_node_test.sh VIDA_BINARY SOURCE_DIR
set -euo pipefail
vida=$(readlink -f "$1")
src=$(readlink -f "$2")
tmp=$(mktemp -d /tmp/vida-slurm2.XXXXXX)
chmod 755 "$tmp"
hub=vsh$$ ns1=vsa$$ ns2=vsb$$
pids=()
cleanup() {
  # Jobs first (this test's own cluster: SLURM_CONF is its config), while slurmd can end their
  # steps; then the daemons.
  if [ -n "${SLURM_CONF:-}" ]; then
    in_hub scancel --user="$(id -un)" 2>/dev/null || true
    for _ in $(seq 50); do [ -z "$(in_hub squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  for p in "${pids[@]:-}"; do kill "$p" 2>/dev/null || true; done
  sleep 0.5
  for p in "${pids[@]:-}"; do kill -9 "$p" 2>/dev/null || true; done
  for n in "$hub" "$ns1" "$ns2"; do ip netns del "$n" 2>/dev/null || true; done
  [ -n "${VIDA_KEEP:-}" ] || rm -rf "$tmp"
}
trap cleanup EXIT
trap "exit 1" TERM INT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
die() {
  echo "$*"
  tail -n 20 "$tmp"/*.log "$tmp"/*.out 2>/dev/null || true
  echo "slurm_two_node_test: $pass passed, $((fail + 1)) failed"
  exit 1
}
in_hub() { ip netns exec "$hub" "$@"; }
# Results stored so far (0 while the database is not there yet; never creates it).
stored() { python3 -c "
import sqlite3, sys
try: print(sqlite3.connect('file:' + sys.argv[1] + '?mode=ro', uri=True, timeout=10).execute('SELECT count(*) FROM results').fetchone()[0])
except sqlite3.Error: print(0)" "$1"; }
sql() { python3 -c "import sqlite3, sys; print(sqlite3.connect(sys.argv[1], timeout=10).execute(sys.argv[2]).fetchall())" "$@"; }

# The network: a bridge in the hub, one veth per node.
ip netns add "$hub" || die "cannot make network namespaces (root needed)"
ip netns add "$ns1"
ip netns add "$ns2"
ip -n "$hub" link set lo up
ip -n "$hub" link add br0 type bridge
ip -n "$hub" addr add 10.77.0.1/24 dev br0
ip -n "$hub" link set br0 up
i=0
for n in "$ns1" "$ns2"; do
  i=$((i + 1))
  ip -n "$hub" link add "p$i" type veth peer name eth0 netns "$n"
  ip -n "$hub" link set "p$i" master br0 up
  ip -n "$n" addr add "10.77.0.1$i/24" dev eth0
  ip -n "$n" link set eth0 up
  ip -n "$n" link set lo up
done

mungekey -c -k "$tmp/munge.key" 2>/dev/null || dd if=/dev/urandom of="$tmp/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$tmp/munge.key"
munged --force --key-file="$tmp/munge.key" --socket="$tmp/munge.sock" --pid-file="$tmp/munged.pid" \
  --log-file="$tmp/munged.log" --seed-file="$tmp/munge.seed"
pids+=("$(cat "$tmp/munged.pid")")

cpus=$(nproc)
mkdir -p "$tmp/state" "$tmp/spool/node1" "$tmp/spool/node2"
cat > "$tmp/slurm.conf" <<CONF
ClusterName=vidatwo
SlurmctldHost=hub(10.77.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=6817
SlurmdPort=6818
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge.sock
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool/%n
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd-%n.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd-%n.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
ReturnToService=2
MpiDefault=none
NodeName=node1 NodeAddr=10.77.0.11 CPUs=$cpus State=UNKNOWN
NodeName=node2 NodeAddr=10.77.0.12 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=node1,node2 Default=YES MaxTime=INFINITE State=UP
CONF
printf "CgroupPlugin=autodetect\nIgnoreSystemd=yes\n" > "$tmp/cgroup.conf"
export SLURM_CONF="$tmp/slurm.conf"
ip netns exec "$hub" unshare --uts sh -c "hostname hub && exec slurmctld -D -f $tmp/slurm.conf" > "$tmp/slurmctld.out" 2>&1 &
pids+=($!)
i=0
for n in "$ns1" "$ns2"; do
  i=$((i + 1))
  # nsenter, not `ip netns exec`: that remounts /sys, and slurmd needs /sys/fs/cgroup.
  nsenter --net="/run/netns/$n" unshare --uts sh -c "hostname node$i && exec slurmd -D -N node$i -f $tmp/slurm.conf" \
    > "$tmp/slurmd-node$i.out" 2>&1 &
  pids+=($!)
done
idle_nodes() { in_hub sinfo -h -N -o "%N %T" 2>/dev/null | grep -cE " (idle|mixed)$" || true; }
for _ in $(seq 150); do [ "$(idle_nodes)" = "2" ] && break; sleep 0.2; done
[ "$(idle_nodes)" = "2" ] || { in_hub sinfo -N || true; die "the two-node cluster did not come up"; }

job_state() { in_hub scontrol show job "$1" 2>/dev/null | grep -o "JobState=[A-Z]*" | head -n 1 | cut -d= -f2; }
wait_job() {  # JOB [SECONDS, default 300]: until it has ended; prints its state
  local s=""
  for _ in $(seq $((${2:-300} * 4))); do
    s=$(job_state "$1")
    case "$s" in COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|"") break ;; esac
    sleep 0.25
  done
  echo "$s"
}
model=$(python3 -c "import sys; print(open(sys.argv[1]).read().split('model:')[1].split('records:')[0])" "$src/configs/demo.yaml")
bench_config() {  # NAME JOBS WORK_S
  printf 'campaign: {name: %s}\nmodel:%s\nrecords:\n  synthetic: {count: 1, duration: 2}\ndesign: {type: benchmark, jobs: %s, work_s: %s}\nexecution: {heartbeat_s: 0.2, liveness: 10}\n' \
    "$1" "$model" "$2" "$3" > "$tmp/$1.yaml"
}
cd "$tmp"

# 1. The demo campaign (every stage) on both nodes; keys made beside the database.
job=$(VIDA="$vida" in_hub sbatch --parsable --nodes=2 --ntasks-per-node=1 --cpus-per-task="$cpus" \
  --output="$tmp/demo-%j.out" "$src/deploy/slurm/vida-campaign.sbatch" "$src/configs/demo.yaml" "$tmp/demo.db")
state=$(wait_job "$job")
[ "$state" = "COMPLETED" ] && ok || { bad "demo campaign job ended ${state:-unknown}"; cat "$tmp/demo-$job.out"; }
counts=$(python3 -c "
import sqlite3, sys
c = sqlite3.connect(sys.argv[1])
print(c.execute(\"SELECT count(*), sum(status = 'done') FROM jobs\").fetchone(),
      c.execute('SELECT count(*), count(DISTINCT job_seq) FROM results').fetchone(),
      c.execute('SELECT count(*) > 0 FROM design_choice WHERE decision IS NOT NULL').fetchone()[0],
      c.execute('PRAGMA integrity_check').fetchone()[0])" "$tmp/demo.db" 2>&1)
[ "$counts" = "(204, 204) (204, 204) 1 ok" ] && ok || bad "demo database: $counts"
port=$((10000 + job % 22000))
grep -q "listening on tcp://0.0.0.0:$port (.*; CURVE)" "$tmp/demo-$job.out" && ok ||
  { bad "demo: not listening on the job's port $port with CURVE"; cat "$tmp/demo-$job.out"; }
[ -f "$tmp/demo.db.keys/scheduler.key" ] && [ -f "$tmp/demo.db.keys/allowed/worker.pub" ] && ok ||
  bad "demo: the script did not make demo.db.keys"

# 2. Test jobs on both nodes: KEYS named but absent, vida on PATH only through VIDA_ENV.
bench_config both 80 0.25
mkdir -p "$tmp/bin"
ln -sf "$vida" "$tmp/bin/vida"
printf 'export PATH=%s/bin:$PATH\nexport VIDA_ENV_SOURCED=yes\n' "$tmp" > "$tmp/env.sh"
job=$(VIDA_ENV="$tmp/env.sh" VIDA_SCHEDULER_ARGS=--allow-test-jobs VIDA_WORKER_ARGS=--allow-test-jobs \
  in_hub sbatch --parsable --nodes=2 --ntasks-per-node=1 --cpus-per-task=1 --output="$tmp/both-%j.out" \
  "$src/deploy/slurm/vida-campaign.sbatch" "$tmp/both.yaml" "$tmp/both.db" "$tmp/both-keys")
state=$(wait_job "$job")
[ "$state" = "COMPLETED" ] && ok || { bad "two-node test-job campaign ended ${state:-unknown}"; cat "$tmp/both-$job.out"; }
got=$(sql "$tmp/both.db" "SELECT count(*) FROM jobs WHERE status = 'done'")
[ "$got" = "[(80,)]" ] && ok || bad "two-node test jobs done: $got of 80"
hosts=$(sql "$tmp/both.db" "SELECT group_concat(host) FROM (SELECT host FROM worker_throughput WHERE jobs_done > 0 GROUP BY host ORDER BY host)")
[ "$hosts" = "[('node1,node2',)]" ] && ok || bad "hosts that ran jobs: $hosts (expected node1 and node2)"
[ -f "$tmp/both-keys/worker.key" ] && grep -q "; CURVE)" "$tmp/both-$job.out" && ok ||
  bad "two-node: KEYS not made or CURVE off"

# A VIDA_ENV that does not exist: the job fails with exit code 2, naming it, before anything runs.
job=$(VIDA="$vida" VIDA_ENV="$tmp/no-such-env.sh" in_hub sbatch --parsable --nodes=1 --output="$tmp/noenv-%j.out" \
  "$src/deploy/slurm/vida-campaign.sbatch" "$tmp/both.yaml" "$tmp/noenv.db")
state=$(wait_job "$job")
exit_code=$(in_hub scontrol show job "$job" | grep -o " ExitCode=[0-9:]*" | cut -d= -f2)
[ "$state" = "FAILED" ] && [ "$exit_code" = "2:0" ] && grep -q "VIDA_ENV=$tmp/no-such-env.sh: no such readable file" "$tmp/noenv-$job.out" &&
  [ ! -e "$tmp/noenv.db" ] && ok || { bad "a missing VIDA_ENV: $state, exit $exit_code"; cat "$tmp/noenv-$job.out"; }

# 3. The job array: one worker per node for a CURVE scheduler outside Slurm (in the hub).
bench_config outside 60 0.25
"$vida" keys generate --dir "$tmp/okeys" --name scheduler > /dev/null
"$vida" keys generate --dir "$tmp/okeys" --name worker > /dev/null
"$vida" keys allow --dir "$tmp/okeys" "$tmp/okeys/worker.pub" > /dev/null
ip netns exec "$hub" "$vida" scheduler --allow-test-jobs "$tmp/outside.yaml" --db "$tmp/outside.db" --bind tcp://10.77.0.1:5600 \
  --keys "$tmp/okeys" --quiet > "$tmp/outside.log" 2>&1 &
sched=$!  # `ip netns exec` execs vida: this is the scheduler's pid
pids+=($sched)
# --cpus-per-task = a whole node: the two tasks cannot share one.
arr=$(VIDA="$vida" VIDA_WORKER_ARGS=--allow-test-jobs in_hub sbatch --parsable --array=0-1 --cpus-per-task="$cpus" \
  --output="$tmp/workers-%A_%a.out" "$src/deploy/slurm/vida-workers.sbatch" tcp://10.77.0.1:5600 "$tmp/okeys")
code=0
wait "$sched" || code=$?
[ "$code" -eq 0 ] && ok || { bad "the outside scheduler exited $code"; cat "$tmp/outside.log"; }
got=$(sql "$tmp/outside.db" "SELECT count(*) FROM jobs WHERE status = 'done'")
[ "$got" = "[(60,)]" ] && ok || bad "array campaign: $got of 60 done"
hosts=$(sql "$tmp/outside.db" "SELECT group_concat(host) FROM (SELECT DISTINCT host FROM workers ORDER BY host)")
[ "$hosts" = "[('node1,node2',)]" ] && ok || { bad "array workers' hosts: $hosts (expected node1 and node2)"; cat "$tmp"/workers-*.out; }
for t in 0 1; do
  s=$(wait_job "${arr}_$t")
  [ "$s" = "COMPLETED" ] || [ -z "$s" ] && ok || bad "array task $t ended $s"
done

# 4. A worker whose scheduler is gone leaves after --idle-exit seconds instead of holding its node.
bench_config orphan 400 0.25
ip netns exec "$hub" "$vida" scheduler --allow-test-jobs "$tmp/orphan.yaml" --db "$tmp/orphan.db" --bind tcp://10.77.0.1:5601 \
  --keys "$tmp/okeys" --quiet > "$tmp/orphan.log" 2>&1 &
sched=$!
pids+=($sched)
arr=$(VIDA="$vida" VIDA_IDLE_EXIT=2 VIDA_WORKER_ARGS=--allow-test-jobs in_hub sbatch --parsable --array=0-0 \
  --cpus-per-task=1 --output="$tmp/orphan-%A_%a.out" "$src/deploy/slurm/vida-workers.sbatch" tcp://10.77.0.1:5601 "$tmp/okeys")
for _ in $(seq 600); do [ "$(stored "$tmp/orphan.db")" -ge 10 ] && break; sleep 0.1; done
[ "$(stored "$tmp/orphan.db")" -ge 10 ] || bad "the orphan campaign did not start"
kill -9 "$sched"
wait "$sched" 2>/dev/null || true
# --idle-exit 2: gone in seconds; 120 s is the bound, not an expected time.
s=$(wait_job "${arr}_0" 120)
case "$s" in COMPLETED|FAILED|"") ok ;; *) bad "an orphaned array worker ended $s"; in_hub scancel "$arr" || true ;; esac
echo "slurm_two_node_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
