#!/usr/bin/env bash
# Renders a Relief scene on a Slurm cluster: a job array with one task per tile (--tiles N, then a merge
# job that runs when every tile succeeded) or one task per frame (--frames A..B). `resume` re-submits only
# the tasks whose output is missing or incomplete (plus the merge). See tools/slurm/README.md.
set -euo pipefail

usage() {
  cat <<'EOF'
Usage:
  relief_slurm.sh submit SCENE -o OUT.exr --tiles N     [options] [-- relief render args...]
  relief_slurm.sh submit SCENE -o OUT_####.exr --frames A..B [options] [-- relief render args...]
  relief_slurm.sh resume WORKDIR [--wait] [--sbatch-arg ARG]...
  relief_slurm.sh status WORKDIR

submit --tiles N     an array of N tasks, task K renders `relief render SCENE --tile K/N` into
                     WORKDIR/tiles/tile_K.exr; a merge job (--dependency=afterok on the array) then
                     writes OUT.exr with `relief merge`. A failed task cancels the merge (resume it).
submit --frames A..B an array of B-A+1 tasks, task I renders frame A+I (`--frames F..F`) into OUT, whose
                     last run of '#'s becomes the zero-padded frame number (as `relief render` does).
resume WORKDIR       re-submits the tasks whose output file is missing or is an interrupted render
                     (relief:complete = false), with the settings of the first submit, and the merge
                     if OUT.exr is missing. Refuses while a job of this render is still queued/running.
                     --sbatch-arg adds sbatch options for these jobs only (e.g. --sbatch-arg=--time=2:00:00).
status WORKDIR       prints each task's output and whether it is done.

Options of submit:
  --cpus-per-task C  CPUs per task (relief gets --threads C unless the render args set --threads)
  --mem M            memory per task and for the merge, as sbatch takes it (4G, 16000M)
  --time T           time limit per task and for the merge (sbatch syntax: 30, 1:00:00, 1-0)
  --partition P      partition;   --account A  account;   --qos Q  quality of service
  --throttle K       at most K tasks of the array run at once (--array=...%K)
  --relief PATH      the relief binary, as the compute nodes see it (default: `relief` on PATH)
  --setup CMD        shell command run before relief in every job (e.g. 'module load relief')
  --workdir DIR      job files, logs and tiles (default: OUT without .exr and '#'s, plus .slurm)
  --sbatch-arg ARG   one more sbatch option for every job (repeatable), e.g. --sbatch-arg=--exclusive
  --wait             return when the merge (or, for frames, the whole array) has ended; exit status
                     non-zero when it failed
Every path is made absolute: the compute nodes must see SCENE, OUT, WORKDIR and relief at the same
paths (a shared filesystem). Job ids are printed on stdout: "array ID" and "merge ID" lines.
EOF
}

die() { echo "relief_slurm: $*" >&2; exit 2; }

# Output of task I (0-based array index), after load_job.
task_output() {
  local i=$1
  if [ "$mode" = tiles ]; then echo "$workdir/tiles/tile_$i.exr"; else frame_output_path "$output" $((first_frame + i)); fi
}

# The last run of '#'s becomes the frame number zero-padded to the run's length; without '#',
# _NNNN (4 digits) goes before the extension. Mirrors relief's frame_output_path.
frame_output_path() {
  local pattern=$1 frame=$2
  if [[ "$pattern" =~ ^(.*[^#]|)(#+)([^#]*)$ ]]; then
    printf '%s%0*d%s\n' "${BASH_REMATCH[1]}" "${#BASH_REMATCH[2]}" "$frame" "${BASH_REMATCH[3]}"
  else
    local dir=${pattern%/*} file=${pattern##*/}
    [ "$dir" = "$pattern" ] && dir="" || dir="$dir/"
    local stem=${file%.*} ext=""
    [ "$stem" = "$file" ] || ext=".${file##*.}"
    printf '%s%s_%04d%s\n' "$dir" "$stem" "$frame" "$ext"
  fi
}

# Done: the file exists (relief writes through a temporary and a rename) and is not a partial image
# of an interrupted render (its EXR header holds the string attribute relief:complete = "false").
output_done() {
  [ -f "$1" ] || return 1
  ! head -c 65536 "$1" | LC_ALL=C grep -qaP 'relief:complete\x00string\x00[\x00-\xff]{4}false'
}

load_job() {
  workdir=$(realpath -m "$1")
  [ -f "$workdir/job.conf" ] || die "$workdir/job.conf: not a relief_slurm work directory"
  # shellcheck source=/dev/null
  source "$workdir/job.conf"
}

# sbatch --parsable, printing the job id ("id;cluster" -> "id"); with --wait sbatch returns when the
# job has ended, with its exit status.
sbatch_id() {
  local out rc=0
  out=$(sbatch --parsable "$@") || rc=$?
  out=${out%%$'\n'*}
  echo "${out%%;*}"
  return $rc
}

# Submits the array for the given indices ("0-3" or "1,5"; none: "") and, for tiles when need_merge is
# 1, the merge after it. With wait=1, waits for the last job submitted. Prints "array ID INDICES" and
# "merge ID" lines (also appended to WORKDIR/jobs, which resume reads).
submit_jobs() {
  local indices=$1 need_merge=$2 wait=$3 name id rc=0
  [ "$mode" = tiles ] || need_merge=0
  name=$(basename "${output%.exr}")
  name="relief-${name//#/}"
  local array_wait=() merge_wait=() dependency=()
  if [ "$wait" = 1 ]; then
    if [ "$need_merge" = 1 ]; then merge_wait=(--wait); else array_wait=(--wait); fi
  fi
  if [ -n "$indices" ]; then
    id=$(sbatch_id --array="$indices${throttle:+%$throttle}" --job-name="$name" \
      --output="$workdir/logs/task_%A_%a.log" "${common_opts[@]}" "${task_opts[@]}" "${array_wait[@]}" \
      "$self" task "$workdir") || rc=$?
    [ -n "$id" ] || { echo "relief_slurm: sbatch failed" >&2; return 1; }
    echo "array $id $indices" | tee -a "$workdir/jobs"
    dependency=(--dependency="afterok:$id" --kill-on-invalid-dep=yes)
  fi
  if [ "$need_merge" = 1 ]; then
    id=$(sbatch_id --job-name="$name-merge" --output="$workdir/logs/merge_%j.log" "${dependency[@]}" \
      "${common_opts[@]}" --cpus-per-task=1 "${merge_wait[@]}" "$self" merge "$workdir") || rc=$?
    [ -n "$id" ] || { echo "relief_slurm: sbatch failed" >&2; return 1; }
    echo "merge $id" | tee -a "$workdir/jobs"
  fi
  [ "$wait" = 1 ] || return 0
  # Judge by the files: sbatch --wait returns 0 for a merge that was cancelled because a task failed.
  local missing
  missing=$(missing_tasks)
  if [ -n "$missing" ]; then
    echo "relief_slurm: task(s) $missing failed (logs in $workdir/logs); fix, then: $self resume $workdir" >&2
    return 1
  fi
  if [ "$mode" = tiles ] && ! output_done "$output"; then
    echo "relief_slurm: the merge failed (logs in $workdir/logs); then: $self resume $workdir" >&2
    return 1
  fi
  return $rc
}

# Array indices whose output is missing or incomplete, space-separated.
missing_tasks() {
  local i list=()
  for ((i = 0; i < count; i++)); do output_done "$(task_output $i)" || list+=("$i"); done
  echo "${list[*]}"
}

# A bash array assignment that job.conf can source: NAME=( 'a b' c ).
conf_array() {
  printf '%s=(' "$1"
  shift
  [ $# -eq 0 ] || printf ' %q' "$@"
  printf ' )\n'
}

cmd_submit() {
  local scene="" tiles="" frames="" cpus="" mem="" time="" partition="" account="" qos="" wait=0
  local relief_bin=relief
  output="" workdir="" throttle="" setup="" extra=() sbatch_extra=()
  [ $# -gt 0 ] || { usage >&2; exit 2; }
  while [ $# -gt 0 ]; do
    case $1 in
      -h|--help) usage; exit 0 ;;
      -o|--output) output=$2; shift ;;
      --tiles) tiles=$2; shift ;;
      --frames) frames=$2; shift ;;
      --cpus-per-task) cpus=$2; shift ;;
      --mem) mem=$2; shift ;;
      --time) time=$2; shift ;;
      --partition) partition=$2; shift ;;
      --account) account=$2; shift ;;
      --qos) qos=$2; shift ;;
      --throttle) throttle=$2; shift ;;
      --relief) relief_bin=$2; shift ;;
      --setup) setup=$2; shift ;;
      --workdir) workdir=$2; shift ;;
      --sbatch-arg) sbatch_extra+=("$2"); shift ;;
      --sbatch-arg=*) sbatch_extra+=("${1#--sbatch-arg=}") ;;
      --wait) wait=1 ;;
      --) shift; extra=("$@"); break ;;
      -*) die "unknown option $1 (see --help)" ;;
      *) [ -z "$scene" ] || die "two scenes: $scene and $1"; scene=$1 ;;
    esac
    shift
  done
  [ -n "$scene" ] || die "no scene"
  [ -f "$scene" ] || die "$scene: no such file"
  [ -n "$output" ] || die "no -o OUT.exr"
  if [ -n "$tiles" ] && [ -n "$frames" ]; then die "--tiles and --frames exclude each other"; fi
  if [ -n "$tiles" ]; then
    [[ "$tiles" =~ ^[1-9][0-9]*$ ]] || die "--tiles $tiles: expected a positive count"
    mode=tiles count=$tiles first_frame=0
  elif [ -n "$frames" ]; then
    [[ "$frames" =~ ^(-?[0-9]+)\.\.(-?[0-9]+)$ ]] || die "--frames $frames: expected A..B"
    first_frame=${BASH_REMATCH[1]} count=$((BASH_REMATCH[2] - BASH_REMATCH[1] + 1))
    [ "$count" -ge 1 ] || die "--frames $frames: A > B"
    mode=frames
  else
    die "give --tiles N or --frames A..B"
  fi
  for a in "${extra[@]}"; do
    case $a in -o|--output|--tile|--region|--frames) die "render args must not set $a (relief_slurm sets it)" ;; esac
  done
  # The relief binary as a path: resolve a bare name on PATH now, so tasks run the same one.
  if [[ "$relief_bin" != */* ]]; then
    relief_bin=$(command -v "$relief_bin") || die "relief not found on PATH (give --relief PATH)"
  fi
  relief=$(realpath -m "$relief_bin")
  scene=$(realpath -m "$scene")
  output=$(realpath -m "$output")
  if [ -z "$workdir" ]; then
    local base=${output%.exr}
    base=${base//#/}
    base=${base%[_.-]}
    workdir="$base.slurm"
  fi
  workdir=$(realpath -m "$workdir")
  [ ! -e "$workdir/job.conf" ] || die "$workdir holds another submit (resume it, or remove the directory)"
  mkdir -p "$workdir/tiles" "$workdir/logs" "$(dirname "$output")"

  common_opts=()
  [ -n "$mem" ] && common_opts+=(--mem="$mem")
  [ -n "$time" ] && common_opts+=(--time="$time")
  [ -n "$partition" ] && common_opts+=(--partition="$partition")
  [ -n "$account" ] && common_opts+=(--account="$account")
  [ -n "$qos" ] && common_opts+=(--qos="$qos")
  common_opts+=("${sbatch_extra[@]}")
  task_opts=()
  [ -n "$cpus" ] && task_opts+=(--cpus-per-task="$cpus")
  {
    echo "# relief_slurm.sh job settings, sourced by its tasks and by resume"
    local v
    for v in mode count first_frame scene output relief workdir throttle setup; do printf '%s=%q\n' "$v" "${!v}"; done
    conf_array extra "${extra[@]}"
    conf_array common_opts "${common_opts[@]}"
    conf_array task_opts "${task_opts[@]}"
  } >"$workdir/job.conf"
  submit_jobs "0-$((count - 1))" 1 "$wait"
}

cmd_resume() {
  [ $# -ge 1 ] || die "resume WORKDIR [--wait] [--sbatch-arg ARG]..."
  [ "$1" = -h ] || [ "$1" = --help ] && { usage; exit 0; }
  local dir=$1 wait=0 more=()
  shift
  while [ $# -gt 0 ]; do
    case $1 in
      --wait) wait=1 ;;
      --sbatch-arg) more+=("$2"); shift ;;
      --sbatch-arg=*) more+=("${1#--sbatch-arg=}") ;;
      *) die "resume: unknown option $1 (see --help)" ;;
    esac
    shift
  done
  load_job "$dir"
  common_opts+=("${more[@]}")   # later sbatch options override earlier ones, e.g. a longer --time
  # Never double-submit: a job of this render still known to slurmctld as pending or running.
  if [ -f "$workdir/jobs" ]; then
    local ids active
    ids=$(awk '{print $2}' "$workdir/jobs" | sort -u)
    active=$(squeue -h -u "$(id -un)" -o '%F %T' | awk 'NR==FNR {want[$1]; next} ($1 in want) {print $1 " " $2}' <(echo "$ids") - | sort -u)
    [ -z "$active" ] || die "jobs of this render are still queued or running (${active//$'\n'/, }); wait or scancel them first"
  fi
  local missing
  read -r -a missing <<<"$(missing_tasks)"
  local need_merge=0
  [ "$mode" = tiles ] && ! output_done "$output" && need_merge=1
  [ "$mode" = tiles ] && [ ${#missing[@]} -gt 0 ] && need_merge=1
  if [ ${#missing[@]} -eq 0 ] && [ "$need_merge" = 0 ]; then
    echo "relief_slurm: nothing to resume: every output of $workdir is done" >&2
    return 0
  fi
  local what="${#missing[@]} of $count tasks"
  [ ${#missing[@]} -eq 0 ] || what="$what (${missing[*]})"
  [ "$need_merge" = 0 ] || what="$what and the merge"
  echo "relief_slurm: re-submitting $what" >&2
  submit_jobs "$(IFS=,; echo "${missing[*]}")" "$need_merge" "$wait"
}

cmd_status() {
  [ $# -ge 1 ] || die "status WORKDIR"
  load_job "$1"
  local i done=0 f
  for ((i = 0; i < count; i++)); do
    f=$(task_output $i)
    if output_done "$f"; then echo "task $i done    $f"; done=$((done + 1)); else echo "task $i missing $f"; fi
  done
  if [ "$mode" = tiles ]; then
    if output_done "$output"; then echo "merge  done    $output"; else echo "merge  missing $output"; fi
  fi
  echo "$done of $count tasks done" >&2
}

# Inside a job (run by sbatch): one array task, or the merge.
run_setup() {
  [ -n "$setup" ] || return 0
  set +u   # module and environment scripts often read unset variables
  eval "$setup"
  set -u
}

cmd_task() {
  load_job "$1"
  local i=${SLURM_ARRAY_TASK_ID:?not in a Slurm array task}
  run_setup
  local threads=()
  local n=${SLURM_CPUS_PER_TASK:-${SLURM_CPUS_ON_NODE:-}}
  [[ " ${extra[*]} " == *" --threads "* || " ${extra[*]} " == *" --threads="* ]] || { [ -n "$n" ] && threads=(--threads "$n"); }
  echo "relief_slurm: task $i of $count on $(hostname), ${n:-all} threads: $(task_output "$i")" >&2
  if [ "$mode" = tiles ]; then
    exec "$relief" render "$scene" -o "$(task_output "$i")" --tile "$i/$count" "${threads[@]}" "${extra[@]}"
  else
    local frame=$((first_frame + i))
    exec "$relief" render "$scene" -o "$output" --frames "$frame..$frame" "${threads[@]}" "${extra[@]}"
  fi
}

cmd_merge() {
  load_job "$1"
  run_setup
  local tiles=() i
  for ((i = 0; i < count; i++)); do tiles+=("$(task_output $i)"); done
  exec "$relief" merge "${tiles[@]}" -o "$output"
}

# Jobs run this script (sbatch copies it at submission); tasks read WORKDIR/job.conf when they start.
self=$(realpath "${BASH_SOURCE[0]}")
[ $# -gt 0 ] || { usage >&2; exit 2; }
command=$1
shift
case $command in
  submit) cmd_submit "$@" ;;
  resume) cmd_resume "$@" ;;
  status) cmd_status "$@" ;;
  task) cmd_task "$@" ;;
  merge) cmd_merge "$@" ;;
  -h|--help|help) usage ;;
  *) usage >&2; exit 2 ;;
esac
