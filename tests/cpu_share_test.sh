#!/bin/sh
# bench/cpu_share.sh: refuses bad shares, and runs its command in a CPU cgroup whose
# quota is the share of the machine (read back from the group the command finds itself
# in). Exit 77 (skipped) without root or a writable CPU cgroup controller.
set -u
script=$1
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

for bad in abc 0 1.5 -1 0.001 1.2.3; do
  if out=$("$script" "$bad" true 2>&1); then fail "share '$bad' was accepted"; fi
  echo "$out" | grep -q "SHARE" || fail "share '$bad': no word about SHARE in: $out"
done
if "$script" 0.5 2>/dev/null; then fail "no command was accepted"; fi

[ "$(id -u)" = 0 ] || { echo "skipped: not root"; exit 77; }
if [ -f /sys/fs/cgroup/cgroup.controllers ]; then
  probe=/sys/fs/cgroup/hulltrack_cpu_share_probe_$$
else
  probe=/sys/fs/cgroup/cpu/hulltrack_cpu_share_probe_$$
fi
mkdir "$probe" 2>/dev/null || { echo "skipped: no writable CPU cgroup"; exit 77; }
quota_file=no
[ -f "$probe/cpu.max" ] || [ -f "$probe/cpu.cfs_quota_us" ] && quota_file=yes
rmdir "$probe"
[ $quota_file = yes ] || { echo "skipped: the cgroup has no CPU quota"; exit 77; }

cores=$(nproc)
# The command prints its cgroup's quota and period as the script set them.
report='
if [ -f /sys/fs/cgroup/cgroup.controllers ]; then
  g=$(sed -n "s/^0:://p" /proc/self/cgroup)
  cat "/sys/fs/cgroup$g/cpu.max"
else
  g=$(sed -n "s/^[0-9]*:\([^:]*,\)\{0,1\}cpu\(,[^:]*\)\{0,1\}://p" /proc/self/cgroup)
  echo "$(cat /sys/fs/cgroup/cpu$g/cpu.cfs_quota_us) $(cat /sys/fs/cgroup/cpu$g/cpu.cfs_period_us)"
fi'
got=$("$script" 0.5 sh -c "$report" 2>/dev/null) || fail "the command did not run: $got"
want="$((cores * 1500)) 3000"
[ "$got" = "$want" ] || fail "quota and period '$got', expected '$want'"
# The group is gone once the command has ended, and the command's exit status is kept.
for left in /sys/fs/cgroup/hulltrack_cpu_share_* /sys/fs/cgroup/cpu/hulltrack_cpu_share_*; do
  [ -e "$left" ] && fail "the cgroup $left was left behind"
done
"$script" 0.5 sh -c 'exit 3' 2>/dev/null
[ $? = 3 ] || fail "the command's exit status was not passed on"
echo "ok: $got"
