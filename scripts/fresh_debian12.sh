#!/usr/bin/env bash
# Runs the README's set-up on a brand-new Debian 12: a debootstrap chroot
# (minbase) holding nothing but the base system, make, git and
# ca-certificates; a clone of this checkout's HEAD inside it and ../shared
# beside it (read-only), then `make test` and `make demo`, each timed.
#
#   sudo bash scripts/fresh_debian12.sh [ROOT]   (ROOT: /var/tmp/stereocell-bookworm)
#
# Needs root (debootstrap, chroot, mounts) and Debian's mirror. What it
# prints last is the two timings and the test summary; the whole log is
# ROOT.log. The chroot is left in place for a look; KEEP=0 removes it.
set -euo pipefail

top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
root="${1:-/var/tmp/stereocell-bookworm}"
mirror="${MIRROR:-http://deb.debian.org/debian}"
shared="$(cd "$top/.." && pwd)/shared"
log="$root.log"

if [ "$(id -u)" -ne 0 ]; then
  echo "fresh_debian12: needs root (debootstrap, chroot and mounts)" >&2
  exit 2
fi
if ! command -v debootstrap >/dev/null; then
  apt-get install -y -q --no-install-recommends debootstrap >/dev/null
fi

cleanup() {
  for m in work/shared dev/shm dev/pts dev sys proc; do
    mountpoint -q "$root/$m" && umount -l "$root/$m" || true
  done
  if [ "${KEEP:-1}" = 0 ]; then rm -rf "$root"; fi
}
trap cleanup EXIT

if [ -e "$root" ]; then
  echo "fresh_debian12: $root exists; remove it first (a fresh machine is the point)" >&2
  exit 2
fi
echo "fresh_debian12: debootstrap bookworm into $root"
debootstrap --variant=minbase --include=make,git,ca-certificates bookworm \
  "$root" "$mirror" >"$log" 2>&1
cp /etc/resolv.conf "$root/etc/resolv.conf"
# The sources an installed Debian 12 has: updates and security beside main.
cat >"$root/etc/apt/sources.list" <<EOS
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb http://deb.debian.org/debian-security bookworm-security main
EOS
mount -t proc proc "$root/proc"
mount --rbind /sys "$root/sys"
mount --rbind /dev "$root/dev"
# Where this machine reaches the internet through a TLS proxy with its own
# certificate authority (in /usr/local/share/ca-certificates), the chroot
# trusts it too, and Node.js (which keeps its own list) is told of it: a
# real fresh machine on a plain network needs neither.
extra_ca=""
if ls /usr/local/share/ca-certificates/*.crt >/dev/null 2>&1; then
  mkdir -p "$root/usr/local/share/ca-certificates"
  cp /usr/local/share/ca-certificates/*.crt "$root/usr/local/share/ca-certificates/"
  chroot "$root" update-ca-certificates >/dev/null 2>&1
  extra_ca="NODE_EXTRA_CA_CERTS=/etc/ssl/certs/ca-certificates.crt"
fi
mkdir -p "$root/work/main" "$root/work/shared"
if [ -d "$shared" ]; then mount --bind -o ro "$shared" "$root/work/shared"; fi
git clone -q "$top" "$root/work/main"

run_in() {
  chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/sbin:/usr/bin:/sbin:/bin \
    LANG=C.UTF-8 $extra_ca bash -c "cd /work/main && $1"
}
echo "fresh_debian12: node before make: $(run_in 'command -v node || echo none')"
t0=$(date +%s)
status=0
run_in "make test" >>"$log" 2>&1 || status=$?
t1=$(date +%s)
demo=0
run_in "make demo" >>"$log" 2>&1 || demo=$?
t2=$(date +%s)
grep -E "tests passed|tests failed|Failed|\(Failed\)|\(SEGFAULT\)|Not Run" "$log" | tail -20 || true
echo "fresh_debian12: node in the chroot: $(run_in 'node --version')"
echo "fresh_debian12: make test exit $status in $(( (t1 - t0) / 60 )) min $(( (t1 - t0) % 60 )) s"
echo "fresh_debian12: make demo exit $demo in $(( (t2 - t1) / 60 )) min $(( (t2 - t1) % 60 )) s"
[ "$status" -eq 0 ] && [ "$demo" -eq 0 ]
