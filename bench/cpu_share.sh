#!/bin/sh
# Runs a command on a share of this machine's CPU time, as if the machine were that
# much slower: a Linux CPU cgroup whose quota is SHARE x cores x the period. For the
# throughput targets on a machine in a slow stretch (a shared VM's neighbours can slow
# every core by 2-3x for minutes), without waiting for one:
#
#   bench/cpu_share.sh 0.333 ./build/src/hulltrack bench --voxels two-inch
#
# is `hulltrack bench` on a third of the machine. Needs root (it writes the cgroup
# files); cgroup v2 (cpu.max) or v1 (the cpu controller's cfs quota). The quota is
# enforced every period (3 ms: short next to a second of frames, long next to one
# frame), so the command runs at full speed for a share of each period and not at all
# for the rest; the frame rate that gives is bound by the cores' total work, as in a
# slow stretch, though the hand-offs between threads are not slowed.
set -eu

usage() {
  echo "usage: $0 SHARE COMMAND [ARGS...]   (SHARE in (0, 1]: the part of the machine's CPU time)" >&2
  exit 1
}
[ $# -ge 2 ] || usage
share=$1
shift
case $share in
  '' | *[!0-9.]* | *.*.*) echo "$0: SHARE '$share' is not a number" >&2; exit 1 ;;
esac
cores=$(nproc)
period=3000  # microseconds
quota=$(awk -v s="$share" -v c="$cores" -v p="$period" \
  'BEGIN { q = int(s * c * p + 0.5); if (s <= 0 || s > 1 || q < 1000) exit 1; print q }') || {
  echo "$0: SHARE must be in (0, 1], and at least $(awk -v c="$cores" -v p="$period" 'BEGIN { printf "%.3f", 1000 / (c * p) }') here (a quota of 1 ms a period)" >&2
  exit 1
}
if [ "$(id -u)" != 0 ]; then
  echo "$0: needs root, to write the cgroup's files" >&2
  exit 1
fi

name=hulltrack_cpu_share_$$
if [ -f /sys/fs/cgroup/cgroup.controllers ]; then
  root=/sys/fs/cgroup  # v2 alone
elif [ -f /sys/fs/cgroup/cpu/cpu.cfs_quota_us ]; then
  root=/sys/fs/cgroup/cpu  # v1's cpu controller
else
  echo "$0: found no CPU cgroup controller under /sys/fs/cgroup" >&2
  exit 1
fi
group=$root/$name
mkdir "$group"
trap 'rmdir "$group" 2>/dev/null || true' EXIT
if [ -f "$group/cpu.max" ]; then
  echo "$quota $period" >"$group/cpu.max"
elif [ -f "$group/cpu.cfs_quota_us" ]; then
  echo "$period" >"$group/cpu.cfs_period_us"
  echo "$quota" >"$group/cpu.cfs_quota_us"
else
  echo "$0: the cgroup has no CPU quota (with cgroup v2: echo +cpu > $root/cgroup.subtree_control)" >&2
  exit 1
fi
echo "$0: running on $share of $cores cores ($quota us of CPU time every $period us)" >&2
# The command in a child shell moved into the group (a command of its own, so that the
# trap above can remove the group once it has ended).
sh -c 'echo $$ >"$1/cgroup.procs" && shift && exec "$@"' sh "$group" "$@"
