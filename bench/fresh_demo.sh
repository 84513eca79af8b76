#!/usr/bin/env bash
# The README's `scripts/demo` on a machine that has never seen the project, timed by phase:
# a Debian 12 minbase chroot made by debootstrap (packages from deb.debian.org), a clone of
# this repository's HEAD, then scripts/setup (install), scripts/build --target oddsweep
# (build) and scripts/demo (the studies and figures; its build is then a no-op).
# Needs root and debootstrap (apt-get install debootstrap); about 6 minutes on 2 cores.
# Not part of scripts/bench: it downloads ~400 MB. Results: bench/README.md#a-fresh-machines-demo
#   sudo bench/fresh_demo.sh [CHROOT_FOLDER]      (default /tmp/oddsweep-fresh, removed first)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
chroot_dir=${1:-/tmp/oddsweep-fresh}
[[ $(id -u) -eq 0 ]] || { echo "bench/fresh_demo.sh: needs root (chroot)" >&2; exit 2; }
command -v debootstrap >/dev/null || { echo "bench/fresh_demo.sh: needs debootstrap" >&2; exit 2; }
unmount() {
  for m in dev/pts dev proc sys; do umount "$chroot_dir/$m" 2>/dev/null || true; done
}
trap unmount EXIT
rm -rf "$chroot_dir"
mkdir -p "$chroot_dir"
start=$SECONDS
debootstrap --variant=minbase bookworm "$chroot_dir" http://deb.debian.org/debian >/dev/null
echo "debootstrap: $((SECONDS - start)) s (not counted: the machine itself)"
mount -t proc proc "$chroot_dir/proc"
mount --bind /dev "$chroot_dir/dev"
mount --bind /dev/pts "$chroot_dir/dev/pts"
mount -t sysfs sys "$chroot_dir/sys"
cp /etc/resolv.conf "$chroot_dir/etc/resolv.conf"
git clone -q "$root" "$chroot_dir/root/oddsweep"
chroot "$chroot_dir" /usr/bin/env -i HOME=/root TERM=dumb \
  PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin bash -c '
  set -e
  cd /root/oddsweep
  t0=$(date +%s.%N); scripts/setup
  t1=$(date +%s.%N); scripts/build --target oddsweep >/tmp/build.log 2>&1
  t2=$(date +%s.%N); scripts/demo >/tmp/demo.log 2>&1
  t3=$(date +%s.%N)
  python3 -c "print(\"install %.1f s, build %.1f s, studies and figures %.1f s, all %.1f s\" %
                    ($t1 - $t0, $t2 - $t1, $t3 - $t2, $t3 - $t0))"
  echo "$(ls results/*.h5 | wc -l) results files, $(ls results/*.png | wc -l) figures"'
