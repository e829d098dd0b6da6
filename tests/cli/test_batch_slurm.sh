#!/usr/bin/env bash
# marey batch --emit slurm on a real single-node Slurm started here (munged, slurmctld,
# slurmd as root on localhost, on ports and in folders of its own, stopped on exit): the
# script's array (2 inputs per index, %2 throttling) runs the recipe over the shared
# mocap files; the outputs, the per-index logs, the report collected with --report and
# the contact sheet are checked. A corrupt input fails its index (and only its task), and
# --report says so. Skips where Slurm, munge or root are missing.
# usage: bash test_batch_slurm.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
. "$(dirname "$0")/lib.sh"
CHECK="$(cd "$(dirname "$0")" && pwd)/batch_check.py"
command -v python3 > /dev/null 2>&1 || skip "python3 is not installed (the report checks)"
for p in munged slurmctld slurmd sbatch squeue sinfo; do
    command -v $p > /dev/null 2>&1 || PATH=$PATH:/usr/sbin command -v $p > /dev/null 2>&1 ||
        skip "$p is not installed (Debian: slurm-wlm, munge)"
done
PATH=$PATH:/usr/sbin
[ "$(id -u)" -eq 0 ] || skip "starting slurmctld and slurmd needs root"
[ -d "$SHARED/mocap" ] || skip "no shared mocap folder at '$SHARED/mocap'"
T=$(mktemp -d)
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# The daemons are stopped by the pids in their pid files, whatever happens.
stop_daemons() {
    local f pid
    for f in slurmd slurmctld munged; do
        [ -s "$T/$f.pid" ] || continue
        pid=$(cat "$T/$f.pid")
        kill "$pid" 2> /dev/null
        for _ in $(seq 100); do
            kill -0 "$pid" 2> /dev/null || break
            sleep 0.05
        done
        kill -9 "$pid" 2> /dev/null
    done
}
trap 'stop_daemons; rm -rf "$T"' EXIT

if ! "$MAREY" render "$SHARED/mocap/rotation_first_root.bvh" --size 32x24 --duration 0 -o "$T/probe.png" 2> "$T/err"; then
    no_device "$T/err" && skip "no graphics device for marey render"
    fail "marey render failed: $(cat "$T/err")"
fi

# ---- a Slurm of one node ----
host=$(hostname -s)
# Two free ports next to each other, away from Slurm's defaults (6817, 6818).
port=""
for _ in $(seq 50); do
    p=$((20000 + RANDOM % 30000))
    if ! (exec 3<> /dev/tcp/127.0.0.1/$p) 2> /dev/null && ! (exec 3<> /dev/tcp/127.0.0.1/$((p + 1))) 2> /dev/null; then
        port=$p
        break
    fi
done
[ -n "$port" ] || skip "no free port pair found"
mkdir "$T/state" "$T/spool"
head -c 1024 /dev/urandom > "$T/munge.key"
chmod 400 "$T/munge.key"
munged --force --key-file="$T/munge.key" --socket="$T/munge.sock" --pid-file="$T/munged.pid" \
    --log-file="$T/munged.log" --seed-file="$T/munged.seed" 2> "$T/err" ||
    { fail "munged did not start: $(cat "$T/err")"; finish "$fails"; }
cat > "$T/slurm.conf" << EOF
ClusterName=marey$port
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
AuthInfo=socket=$T/munge.sock
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmUser=root
SlurmdUser=root
ReturnToService=2
MailProg=/bin/true
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$T/slurm.conf
slurmctld 2> "$T/err" || { fail "slurmctld did not start: $(cat "$T/err")"; finish "$fails"; }
slurmd 2> "$T/err" || { fail "slurmd did not start: $(cat "$T/err")"; finish "$fails"; }
state=""
for _ in $(seq 300); do
    state=$(sinfo -h -o %T 2> /dev/null)
    [ "$state" = idle ] && break
    sleep 0.1
done
[ "$state" = idle ] || { fail "the node is not idle after 30 s: '$state' ($(tail -5 "$T/slurmctld.log"))"; finish "$fails"; }

# sbatch_wait SCRIPT: submits it and waits for the whole array to leave the queue.
sbatch_wait() {
    local jid
    jid=$(sbatch --parsable "$1" 2> "$T/err") || { fail "sbatch: $(cat "$T/err")"; return 1; }
    for _ in $(seq 1200); do
        [ -z "$(squeue -h -j "$jid" 2> /dev/null)" ] && return 0
        sleep 0.1
    done
    fail "the array $jid did not finish within 120 s: $(squeue -j "$jid")"
    scancel "$jid" 2> /dev/null
    return 1
}

# ---- the recipe through an array ----
cd "$T" || exit 1
mkdir in
for f in "$SHARED"/mocap/*.bvh; do ln -s "$f" "in/$(basename "$f")"; done
cat > r.json << 'EOF'
{
  "inputs": "in/*.bvh",
  "out": "out",
  "steps": [
    {"run": "convert", "to": "glb"},
    {"run": "info"},
    {"run": "render", "args": ["--size", "96x72", "--fps", "5", "--duration", "1"], "to": "gif"}
  ]
}
EOF
STEPS=glb,-,gif
names="cmu_12_01_walk pirouette pybvh_test1 pybvh_test2 rotation_first_root"
all_but() {
    local s=$1 n o
    shift
    for n in $names; do
        o="$n=$s"
        for x in "$@"; do case $x in "$n="*) o=$x ;; esac; done
        printf '%s\n' "$o"
    done
}

"$MAREY" batch r.json --emit slurm --tasks-per-index 2 --throttle 2 --sbatch --time=0:05:00 -o job.sh 2> err ||
    fail "--emit slurm: $(cat err)"
grep -qx "#SBATCH --array=0-2%2" job.sh || fail "job.sh: no 3-index array throttled to 2: $(grep SBATCH job.sh)"
grep -qx "#SBATCH --time=0:05:00" job.sh || fail "job.sh: the --sbatch line is missing"
bash -n job.sh || fail "job.sh is not valid bash"
[ -d out/.batch ] || fail "--emit slurm did not make the logs' folder"
sbatch_wait job.sh
for i in 0 1 2; do
    log=$(ls out/.batch/slurm-*_$i.log 2> /dev/null | head -1)
    [ -n "$log" ] || { fail "no log of index $i"; continue; }
    want=$([ $i -eq 2 ] && echo "1 task: 1 done" || echo "2 tasks: 2 done")
    grep -q "$want" "$log" || fail "index $i: $(cat "$log")"
done
[ ! -e out/batch.json ] || fail "an array index wrote the batch's report"
"$MAREY" batch r.json --report 2> err || fail "--report: exit $? ($(cat err))"
python3 "$CHECK" out $STEPS $(all_but done) || fail "batch_check after the array"

# ---- again, with one output deleted and one input corrupt ----
rm out/pirouette.gif out/.batch/slurm-*.log
rm in/pybvh_test2.bvh
printf 'HIERARCHY\nROOT hip\n{\n  OFFSET 0 0\n' > in/pybvh_test2.bvh
sbatch_wait job.sh
grep -q "1 done, 1 up to date" out/.batch/slurm-*_0.log || fail "index 0: $(cat out/.batch/slurm-*_0.log)"
grep -q "0 done, 1 up to date, 1 failed" out/.batch/slurm-*_1.log || fail "index 1: $(cat out/.batch/slurm-*_1.log)"
"$MAREY" batch r.json --report 2> err
rc=$?
[ "$rc" -eq 1 ] || fail "--report with a failed task: exit $rc, wanted 1"
grep -qF "in/pybvh_test2.bvh (step 0, convert): marey convert: in/pybvh_test2.bvh:4:" err || fail "--report: $(cat err)"
python3 "$CHECK" out $STEPS $(all_but done "pybvh_test2=failed:in/pybvh_test2.bvh:4:") ||
    fail "batch_check with a failed task"

finish "$fails"
