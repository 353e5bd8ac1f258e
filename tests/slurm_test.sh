#!/usr/bin/env bash
# Slurm farm rendering, on a real one-node cluster: starts munged, slurmctld and slurmd on localhost
# (configured here, in a temporary folder, on free ports), renders a scene through
# tools/slurm/relief_slurm.sh as 4 array tasks plus the merge job and checks the merge equals the
# single-process render bit for bit in every channel. Then resume: a deleted tile re-runs alone (the
# other tasks are not re-run) and the merge is again bit-identical; a failed task cancels the merge,
# and resume re-runs just that task. Then --frames: 3 frames as 3 tasks. Needs the Debian
# packages slurm-wlm and munge (scripts/install_deps.sh installs them); fails when the cluster
# cannot start. Usage: slurm_test.sh RELIEF OUT_DIR
set -eu
relief=$(realpath "$1")
out=$(realpath -m "$2")/slurm
cd "$(dirname "$0")/.."
repo=$(pwd)
submit="$repo/tools/slurm/relief_slurm.sh"
scene=scenes/tests/subdiv_creases.json
channels=R,G,B,A,albedo.R,albedo.G,albedo.B,N.X,N.Y,N.Z,Ng.X,Ng.Y,Ng.Z,Z,dicing,displacement
start_time=$SECONDS
rm -rf "$out" && mkdir -p "$out"

fail() { echo "slurm_test: FAIL: $*" >&2; exit 1; }
for c in munged munge slurmctld slurmd sbatch squeue sinfo scontrol scancel; do
  command -v $c >/dev/null || fail "$c not found: install the Debian packages slurm-wlm and munge (bash scripts/slurm_test.sh does)"
done
# Run as a cluster of our own, not inside (or against) another one.
for v in $(compgen -e | grep -E '^(SLURM|SBATCH|SALLOC|SRUN)_' || true); do unset "$v"; done

# --- the cluster: munge key and socket, slurm.conf, state, spool and logs in a short temporary path
# (unix socket paths are limited to 108 bytes) -----------------------------------------------------
cluster=$(mktemp -d /tmp/relief-slurm.XXXXXX)
chmod 755 "$cluster"   # munged wants its socket's folders searchable by all
pids=()
cleanup() {
  local code=$?
  if [ -f "$cluster/slurm.conf" ]; then
    scancel --quiet --user "$(id -un)" 2>/dev/null || true
    scontrol shutdown >/dev/null 2>&1 || true
  fi
  local pid
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null || true
  done
  mkdir -p "$out/cluster-logs"
  cp "$cluster"/*.log "$cluster"/slurm.conf "$out/cluster-logs/" 2>/dev/null || true
  if [ $code -ne 0 ]; then
    echo "--- cluster logs (also in $out/cluster-logs) ---" >&2
    tail -n 25 "$cluster"/*.log >&2 2>/dev/null || true
  fi
  rm -rf "$cluster"
  exit $code
}
trap cleanup EXIT
trap 'exit 130' INT TERM

mkdir -p "$cluster/munge" "$cluster/state" "$cluster/spool"
dd if=/dev/urandom of="$cluster/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$cluster/munge/munge.key"
chmod 755 "$cluster/munge"
socket=$cluster/munge/munge.socket
munged --foreground --force --key-file="$cluster/munge/munge.key" --socket="$socket" \
  --pid-file="$cluster/munge/munged.pid" --seed-file="$cluster/munge/munged.seed" \
  --log-file="$cluster/munged.log" 2>>"$cluster/munged.log" &
pids+=($!)
for _ in $(seq 50); do munge -S "$socket" -n >/dev/null 2>&1 && break; sleep 0.1; done
munge -S "$socket" -n | unmunge -S "$socket" >/dev/null || fail "munged does not run (munged.log below)"

# Two free TCP ports (a connect that fails means nothing listens there).
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
ports=()
while [ ${#ports[@]} -lt 2 ]; do
  p=$((20000 + RANDOM % 30000))
  port_free $p && port_free $((p + 1)) && ports=("$p" "$((p + 1))")
done
# The node as slurmd sees the hardware (CPUs, sockets, cores, memory), so it registers as configured.
node=$(slurmd -C | head -n 1 | sed -E 's/^NodeName=[^ ]+/NodeName=localhost NodeAddr=127.0.0.1/')
[[ "$node" == NodeName=localhost*CPUs=* ]] || fail "slurmd -C printed no node line: $node"
user=$(id -un)
cat >"$cluster/slurm.conf" <<EOF
ClusterName=relieftest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=${ports[0]}
SlurmdPort=${ports[1]}
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$cluster/state
SlurmdSpoolDir=$cluster/spool
SlurmctldPidFile=$cluster/slurmctld.pid
SlurmdPidFile=$cluster/slurmd.pid
# No cgroups: plain process tracking and no task binding, which a container allows.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SchedulerType=sched/backfill
# Start jobs as soon as CPUs free up (the default defers batch jobs for up to 3 s).
SchedulerParameters=batch_sched_delay=0,sched_interval=1
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
$node State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$cluster/slurm.conf
# In the foreground (-D) the daemons log to stderr: no log files in slurm.conf.
slurmctld -D -i >>"$cluster/slurmctld.log" 2>&1 &
pids+=($!)
slurmd -D -N localhost >>"$cluster/slurmd.log" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 60); do
  state=$(sinfo -h -N -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
[ "$state" = idle ] || { scontrol show node localhost >&2 || true; fail "the node did not come up idle (state '${state:-none}')"; }
echo "slurm_test: cluster up in $((SECONDS - start_time)) s: $(sinfo -h -o '%P %D node %c CPUs %m MB')"

# --- the reference and the farm render ----------------------------------------------------------
farm() { timeout 120 bash "$submit" "$@" || fail "relief_slurm.sh $* exited $? (124: timed out)"; }
same_as_whole() {
  "$relief" diff "$1" "$out/whole.exr" --fail 0 --channels $channels | grep -q "max |a-b| 0$" \
    || fail "$1 differs from the single-process render"
}
task_logs() {  # the array indices that ran in array job $1, from their logs task_JOB_INDEX.log
  local f
  for f in "$work/logs/task_$1_"*.log; do [ -e "$f" ] && { f=${f##*_}; echo "${f%.log}"; }; done | sort -n | tr '\n' ' '
}
job_id() { awk -v k="$1" '$1 == k {id = $2} END {print id}' "$2"; }
stamp() { stat -c '%i %y' "$work/tiles/tile_$1.exr"; }

"$relief" render $scene -o "$out/whole.exr" --spp 4 --quiet
work=$out/merged.slurm
farm submit $scene -o "$out/merged.exr" --tiles 4 --cpus-per-task 1 --mem 256M --time 5 \
  --relief "$relief" --wait -- --spp 4 --quiet >"$out/submit.txt"
array=$(job_id array "$out/submit.txt")
[ -n "$array" ] && [ -n "$(job_id merge "$out/submit.txt")" ] || fail "submit printed no array and merge job ids"
[ "$(task_logs "$array")" = "0 1 2 3 " ] || fail "array job $array ran tasks '$(task_logs "$array")', expected 0 1 2 3"
same_as_whole "$out/merged.exr"
bash "$submit" status "$work" 2>&1 | grep -q "^4 of 4 tasks done$" || fail "status does not say 4 of 4 tasks done"
echo "slurm_test: 4 array tasks + merge (jobs $array, $(job_id merge "$out/submit.txt")) bit-identical to the single-process render"

# --- resume: a deleted tile re-runs alone ----------------------------------------------------------
for k in 0 1 3; do stamp $k >"$out/stamp$k"; done
rm "$work/tiles/tile_2.exr"
farm resume "$work" --wait --sbatch-arg=--time=6 >"$out/resume1.txt"
array=$(job_id array "$out/resume1.txt")
[ "$(task_logs "$array")" = "2 " ] || fail "resume ran tasks '$(task_logs "$array")' of job $array, expected only 2"
for k in 0 1 3; do [ "$(stamp $k)" = "$(cat "$out/stamp$k")" ] || fail "resume rewrote tile $k"; done
same_as_whole "$out/merged.exr"
echo "slurm_test: resume re-ran only task 2 (job $array) and the merge; bit-identical again"

# --- resume: nothing to do submits nothing ----------------------------------------------------------
farm resume "$work" >"$out/resume2.txt" 2>"$out/resume2.err"
[ ! -s "$out/resume2.txt" ] && grep -q "nothing to resume" "$out/resume2.err" || fail "resume of a finished render submitted jobs"

# --- a failed task cancels the merge; resume re-runs only it ---------------------------------------
rm "$work/tiles/tile_1.exr" "$out/merged.exr"
mkdir "$work/tiles/tile_1.exr"   # relief refuses a directory as output: task 1 fails
if timeout 120 bash "$submit" resume "$work" --wait >"$out/resume3.txt" 2>"$out/resume3.err"; then
  fail "resume with a failing task reported success"
fi
[ ! -e "$out/merged.exr" ] || fail "the merge ran although a task failed"
merge=$(job_id merge "$out/resume3.txt")
[ -n "$merge" ] || fail "no merge job id in resume's output"
sleep 1
if squeue -h -j "$merge" -t PENDING,RUNNING -o %i 2>/dev/null | grep -q .; then fail "the merge job $merge is still queued after task 1 failed"; fi
rmdir "$work/tiles/tile_1.exr"
farm resume "$work" --wait >"$out/resume4.txt"
array=$(job_id array "$out/resume4.txt")
[ "$(task_logs "$array")" = "1 " ] || fail "resume ran tasks '$(task_logs "$array")' of job $array, expected only 1"
same_as_whole "$out/merged.exr"
echo "slurm_test: a failed task cancelled the merge; resume re-ran only it, bit-identical"

# --- frames: one task per frame ---------------------------------------------------------------------
mkdir -p "$out/frames" "$out/single"
"$relief" render scenes/tests/turntable.json --frames 1..3 -o "$out/single/turntable_####.exr" --spp 2 --quiet
farm submit scenes/tests/turntable.json -o "$out/frames/turntable_####.exr" --frames 1..3 --relief "$relief" \
  --wait -- --spp 2 --quiet >"$out/frames.txt"
array=$(job_id array "$out/frames.txt")
work=$out/frames/turntable.slurm
[ "$(task_logs "$array")" = "0 1 2 " ] || fail "frames array $array ran tasks '$(task_logs "$array")', expected 0 1 2"
for f in 0001 0002 0003; do
  "$relief" diff "$out/frames/turntable_$f.exr" "$out/single/turntable_$f.exr" --fail 0 --channels $channels \
    | grep -q "max |a-b| 0$" || fail "frame $f differs from the single-process render"
done
echo "slurm_test: 3 frames as 3 array tasks bit-identical to the single-process render"
echo "slurm_test: passed in $((SECONDS - start_time)) s"
