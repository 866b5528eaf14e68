#!/usr/bin/env bash
# A planned study submitted with a real `sbatch --array` to a private single-node Slurm
# (slurmctld + slurmd on this host, started here with auth/none on two free ports, stopped on
# exit), collected and compared with the one-machine study in every column that is not a wall time.
# Usage: slurm_array.sh BIN_DIR SCENES_DIR SOURCE_DIR
set -euo pipefail
bin=$1/softcontact scenes=$2 src=$3
work=$(mktemp -d)
fail() { echo "FAIL: $*" >&2; for f in "$work"/log/*.log; do echo "== $f"; tail -n 20 "$f"; done >&2; exit 1; }
for t in slurmctld slurmd sbatch sinfo scontrol; do command -v $t > /dev/null || fail "$t is not installed (slurm-wlm)"; done
mkdir -p "$work"/{state,spool,log}
read -r port_ctld port_d < <(/usr/bin/python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
host=$(hostname -s)
export SLURM_CONF=$work/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=softcontact-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port_ctld
SlurmdPort=$port_d
AuthType=auth/none
CredType=cred/none
ProctrackType=proctrack/pgid
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmUser=$(id -un)
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=study Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
stop() {
  scontrol shutdown > /dev/null 2>&1 || true
  for p in "$work"/slurmd.pid "$work"/slurmctld.pid; do [ -f "$p" ] && kill "$(cat "$p")" 2> /dev/null || true; done
  sleep 1
  rm -rf "$work"
}
trap stop EXIT
slurmctld -i || fail "slurmctld did not start"
slurmd || fail "slurmd did not start"
for i in $(seq 60); do
  [ "$(sinfo -h -o %t 2> /dev/null)" = idle ] && break
  [ "$i" -eq 60 ] && fail "the node is not idle after a minute: $(sinfo 2>&1)"
  sleep 1
done

knobs=(--duration 0.2 --knobs dt,attenuation --values dt=2,1 --values attenuation=0.25,1 --no-images -q)
scene=$scenes/fig4_two_tumours.json
stable() { /usr/bin/python3 "$src/tests/study_stable.py" "$1"; }  # the columns that are not wall times
"$bin" study "$scene" "${knobs[@]}" --out "$work/one"
"$bin" study "$scene" "${knobs[@]}" --plan "$work/plan"
n=$(wc -l < "$work/plan/jobs.txt")
sbatch --wait --array=1-"$n" --chdir="$work/plan" "$src/scripts/study.sbatch" "$work/plan" > "$work/log/sbatch.log" 2>&1 ||
  fail "sbatch --array=1-$n: $(cat "$work/log/sbatch.log")"
[ "$(ls "$work/plan"/softcontact-study-*.out | wc -l)" -eq "$n" ] || fail "expected $n array task logs"
"$bin" study --collect "$work/plan" --no-images -q || fail "collect after the array"
stable "$work/plan/study.csv" | diff <(stable "$work/one/study.csv") - || fail "the sbatch array's study differs"
echo "study plan: a real sbatch --array of $n tasks matches the one-machine study"
