#!/usr/bin/env bash
# `dermis farm` on a real Slurm cluster of one node: munge, slurmctld and slurmd started on
# localhost from a generated slurm.conf in a temporary folder (nothing installed or changed
# system-wide). Submits two frames of the procedural skin patch in three tiles each, cancels
# one task while it renders, checks that the merge refuses the frame with the missing tile
# and takes the other, resubmits, and checks every merged AOV against a single-process render
# of the same frame, pixel bits compared (iinfo --hash).
# With dermis-hdrender (a build with OpenUSD), also two frames (time codes) of an animated stage
# in two tiles each, checked against dermis-hdrender's single-process renders.
#   slurm_one_node.sh DERMIS_EXE [DERMIS_HDRENDER]   exit 77 (skipped) without Slurm or munge
set -euo pipefail
dermis=$1
hdrender=${2:-}
for tool in munged slurmctld slurmd sbatch squeue scancel scontrol iinfo; do
  if ! command -v "$tool" >/dev/null && [ ! -x "/usr/sbin/$tool" ]; then
    echo "SKIPPED: '$tool' is not installed (apt-get install slurm-wlm munge openimageio-tools" \
      "to run the one-node Slurm test)"
    exit 77
  fi
done
export PATH="/usr/sbin:$PATH"
tmp=$(mktemp -d /tmp/dermis-slurm.XXXXXX)
chmod 755 "$tmp"
export SLURM_CONF="$tmp/slurm.conf"
# Keeps the script's own exit status: munged writes its seed file as it exits, so the folder
# is removed only once it has gone (a removal racing it failed a passing run).
cleanup() {
  local status=$?
  scontrol shutdown >/dev/null 2>&1 || true
  sleep 1
  if [ -f "$tmp/munge/munged.pid" ]; then
    local pid
    pid="$(cat "$tmp/munge/munged.pid")"
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  fi
  if [ "${keep:-0}" = 1 ]; then echo "kept $tmp"; else rm -rf "$tmp" || echo "could not remove $tmp"; fi
  exit "$status"
}
trap cleanup EXIT
fail() {
  echo "FAILED: $*"
  for f in "$tmp"/log/*.log "$tmp"/job/logs/*.log; do
    [ -f "$f" ] && { echo "--- $f"; tail -20 "$f"; }
  done
  keep=1
  exit 1
}
# Polls `cmd` until it succeeds, for at most $1 seconds.
wait_for() {
  local limit=$1; shift
  local t0=$SECONDS
  until "$@"; do
    [ $((SECONDS - t0)) -ge "$limit" ] && return 1
    sleep 0.2
  done
}
# The SHA-1 of an image's pixels (not of its file, which holds a date).
pixel_hash() { iinfo --hash "$1" | awk '/SHA-1/ {print $2}'; }
# Every reference image matching $1 (a glob under $tmp/ref) has its merged twin in $tmp/out
# with the same pixel bits; $2 of them.
check_merged() {
  local n=0 ref out
  for ref in "$tmp"/ref/$1; do
    out="$tmp/out/$(basename "$ref")"
    [ -e "$out" ] || fail "$(basename "$ref") was not merged"
    [ -n "$(pixel_hash "$ref")" ] && [ "$(pixel_hash "$ref")" = "$(pixel_hash "$out")" ] ||
      fail "$(basename "$ref"): merged pixels differ from the single-process render"
    n=$((n + 1))
  done
  [ "$n" -eq "$2" ] || fail "compared $n images of $1, not $2"
}
# The render and merge job ids that a submit printed (file $1), then waits for both to end.
wait_for_job() {
  render=$(awk '/^render job/ {print $3}' "$1" | tr -d ':')
  merge=$(awk '/^merge job/ {print $3}' "$1" | tr -d ':')
  [ -n "$render" ] && [ -n "$merge" ] || fail "no job ids in $1"
  [ "${2:-}" = nowait ] || wait_for_end
}
wait_for_end() {
  wait_for 300 bash -c "[ -z \"\$(squeue -h -j $render,$merge)\" ]" || fail "job $render did not end"
}

# munge with its own key and socket.
mkdir -m 700 "$tmp/munge"
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
munged --force --socket="$tmp/munge/socket" --key-file="$tmp/munge/munge.key" \
  --log-file="$tmp/munge/munged.log" --pid-file="$tmp/munge/munged.pid" \
  --seed-file="$tmp/munge/munged.seed"

# Two free ports for slurmctld and slurmd.
free_port() {
  local p
  while :; do
    p=$((20000 + RANDOM % 20000))
    (echo >"/dev/tcp/127.0.0.1/$p") 2>/dev/null || { echo "$p"; return; }
  done
}
host=$(hostname -s)
mkdir -p "$tmp/state" "$tmp/spool" "$tmp/log"
cat >"$SLURM_CONF" <<CONF
ClusterName=dermistest
SlurmctldHost=$host(127.0.0.1)
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/socket
CredType=cred/munge
SlurmUser=$(id -un)
SlurmdUser=$(id -un)
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -i || fail "slurmctld did not start"
slurmd || fail "slurmd did not start"
wait_for 60 bash -c 'sinfo -h -o %t 2>/dev/null | grep -q idle' || fail "the node did not come up"
echo "cluster up: $(sinfo -h -o '%P %D node(s) %t %c cpus')"

# The scene, and each frame rendered in one process.
"$dermis" demo --scene patch -o "$tmp/scene" --spp 1 --width 8 --height 8 -q >/dev/null
scene="$tmp/scene/skin_patch.gltf"
opts=(--spp 256 --width 96 --height 72 --dome "$tmp/scene/sky.exr" --mode hybrid
  --aov color,albedo,normal,depth,primId)
"$dermis" render "$scene" --camera 0,none -o "$tmp/ref/frame.####.exr" -q "${opts[@]}"

cd "$tmp"
"$dermis" farm submit "$scene" --camera 0,none -o "$tmp/out/frame.####.exr" --tiles 3 \
  --dir "$tmp/job" -- "${opts[@]}" | tee "$tmp/submit.txt"
wait_for_job "$tmp/submit.txt" nowait

# Cancel task 1 (frame 1, tile 1) while it renders.
wait_for 120 bash -c "squeue -h -r -j $render -o '%K %t' | grep -q '^1 R'" ||
  fail "task 1 never ran"
scancel "${render}_1"
echo "cancelled task ${render}_1 while it rendered"
wait_for_end
scontrol show job "${render}_1" | grep -q "JobState=CANCELLED" || fail "task 1 is not CANCELLED"
tile1="$tmp/job/tiles/frame-000001/tile-0001.exr"
[ ! -e "$tile1" ] || fail "the cancelled task left a tile"
ls -a "$tmp/job/tiles/frame-000001" | grep -q tmp && echo "(a temporary file of the cancelled task remains; no merge takes it)"
[ ! -e "$tmp/out/frame.0001.exr" ] || fail "frame 1 was merged without its tile 1"
grep -q "missing tile(s) 1 of 3" "$tmp"/job/logs/merge-*.log || fail "the merge did not name the missing tile"
[ -e "$tmp/out/frame.0002.exr" ] || fail "frame 2 was not merged"
echo "merge refused frame 1 (missing tile 1 of 3) and merged frame 2"

"$dermis" farm resubmit "$tmp/job" | tee "$tmp/resubmit.txt"
grep -q "1 task(s) without a tile: 1" "$tmp/resubmit.txt" || fail "resubmit did not take task 1 alone"
wait_for_job "$tmp/resubmit.txt"
grep -q "frame.0002.exr: merged before" "$tmp"/job/logs/merge-"$merge".log ||
  fail "the second merge did not leave frame 2 alone"

# Every AOV of both frames: the same pixel bits as the single-process render.
check_merged 'frame.*.exr' 10
echo "glTF: 10 merged images (2 frames x 5 AOVs) are bit for bit the single-process renders"

if [ -n "$hdrender" ]; then
  # A stage whose ball moves between time codes 1 and 2.
  cat >"$tmp/stage.usda" <<'USDA'
#usda 1.0
(
    metersPerUnit = 1
    upAxis = "Y"
)
def Xform "World"
{
    def Camera "Cam"
    {
        float focalLength = 35
        float horizontalAperture = 36
        float verticalAperture = 24
        double3 xformOp:translate = (0, 0, 6)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    def Sphere "Ball"
    {
        double radius = 1
        double3 xformOp:translate.timeSamples = { 1: (-0.6, 0, 0), 2: (0.6, 0, 0) }
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    def DomeLight "Dome"
    {
        float inputs:intensity = 1
    }
}
USDA
  sopts=(--width 64 --height 48 --spp 16 --aov color,depth,primId)
  "$hdrender" "$tmp/stage.usda" --camera /World/Cam --frames 1-2 -o "$tmp/ref/stage.####.exr" \
    "${sopts[@]}" >/dev/null || fail "dermis-hdrender did not render the stage"
  "$dermis" farm submit "$tmp/stage.usda" --frames 1-2 --camera /World/Cam --tiles 2 \
    --hdrender "$hdrender" -o "$tmp/out/stage.####.exr" --dir "$tmp/stagejob" -- "${sopts[@]}" |
    tee "$tmp/stage-submit.txt"
  wait_for_job "$tmp/stage-submit.txt"
  check_merged 'stage.*.exr' 6
  [ "$(pixel_hash "$tmp/ref/stage.0001.exr")" != "$(pixel_hash "$tmp/ref/stage.0002.exr")" ] ||
    fail "the stage's two frames are the same image: time codes did not reach it"
  echo "USD: 6 merged images (2 time codes x 3 AOVs) are bit for bit dermis-hdrender's"
else
  echo "(no dermis-hdrender given: the stage part needs a build with OpenUSD)"
fi
echo "PASSED"
