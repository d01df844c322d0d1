#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# `make package-test`: the packages `make deb` wrote into $1, installed into a fresh Debian 12
# minbase system (debootstrap, as a new payload computer or planning host would be) and used
# there, with no checkout, build tree or venv of this machine in reach:
#   payload: apt install ./bimproj-payload ./libbimproj0 -> the bimproj user exists, no Python
#            came with it, `systemd-analyze verify` accepts the unit (systemd cannot run as PID 1
#            in a chroot), `bimprojd --config ... --check-config` accepts the installed conffile;
#   host:    apt install ./bimproj-host -> `bimproj-sim setup` + `bimproj plan` on the shipped
#            lab scenario's model write a plan;
#   dev:     apt install ./libbimproj-dev -> pkg-config finds the library;
#   and each package's man pages are installed.
# Needs root (chroot, mounts) and the Debian mirror; takes minutes. The minbase tarball is
# cached in $1/bookworm-minbase.tar.gz.
set -euo pipefail
debs=$(cd "${1:?usage: package-test.sh DEB_DIR}" && pwd)
[ "$(id -u)" -eq 0 ] || { echo "package-test: error: needs root (debootstrap, chroot)" >&2; exit 2; }
for p in bimproj-payload libbimproj0 bimproj-host libbimproj-dev; do
  ls "$debs"/${p}_*.deb >/dev/null 2>&1 || { echo "package-test: error: no ${p}_*.deb in $debs (make deb)" >&2; exit 2; }
done
mirror=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
root=$(mktemp -d /var/tmp/bimproj-pkgtest.XXXXXX)
cleanup() {
  for m in proc dev/pts dev; do mountpoint -q "$root/$m" && umount -l "$root/$m"; done
  rm -rf --one-file-system "$root"
}
trap cleanup EXIT
say() { echo "package-test: $*" >&2; }
tarball=$debs/bookworm-minbase.tar.gz
if [ -f "$tarball" ]; then
  say "unpacking cached minbase system"
  tar -xzf "$tarball" -C "$root"
else
  say "debootstrap --variant=minbase bookworm ($mirror)"
  debootstrap --variant=minbase bookworm "$root" "$mirror" > "$debs/debootstrap.log" 2>&1 ||
    { tail -20 "$debs/debootstrap.log" >&2; exit 1; }
  tar -czf "$tarball" -C "$root" .
fi
mount -t proc proc "$root/proc"
mount --bind /dev "$root/dev"
mkdir -p "$root/tmp/debs"
cp "$debs"/*.deb "$root/tmp/debs/"
cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
# The packages as the chroot sees them (globs expand here, on the build machine's side).
deb() { echo "/tmp/debs/$(basename "$(ls "$debs"/"$1"_*.deb | head -n1)")"; }
in_root() { chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root LANG=C.UTF-8 "$@"; }
export DEBIAN_FRONTEND=noninteractive
# Services cannot start in a chroot: policy-rc.d says so, as it does in image builds.
printf '#!/bin/sh\nexit 101\n' > "$root/usr/sbin/policy-rc.d"; chmod +x "$root/usr/sbin/policy-rc.d"
in_root apt-get update -q > "$debs/package-test.log" 2>&1

say "payload: apt install bimproj-payload libbimproj0"
in_root apt-get install -y -q --no-install-recommends "$(deb bimproj-payload)" "$(deb libbimproj0)" \
  >> "$debs/package-test.log" 2>&1 || { tail -30 "$debs/package-test.log" >&2; exit 1; }
if in_root dpkg-query -W -f='${Status}\n' python3 2>/dev/null | grep -q 'install ok installed'; then
  say "FAIL: the payload pulled in python3"; exit 1
fi
in_root getent passwd bimproj >/dev/null || { say "FAIL: no bimproj user after install (sysusers)"; exit 1; }
in_root systemd-analyze verify /lib/systemd/system/bimprojd.service ||
  { say "FAIL: systemd-analyze verify rejects the installed unit"; exit 1; }
in_root /usr/bin/bimprojd --config /etc/bimproj/bimprojd.conf --check-config ||
  { say "FAIL: bimprojd --check-config rejects the installed conffile"; exit 1; }
in_root dpkg-query -W -f='${Conffiles}\n' bimproj-payload | grep -q /etc/bimproj/bimprojd.conf ||
  { say "FAIL: /etc/bimproj/bimprojd.conf is not a conffile"; exit 1; }

for page in man8/bimprojd.8 man5/bimprojd.conf.5; do
  in_root test -s /usr/share/man/$page.gz || { say "FAIL: no /usr/share/man/$page.gz"; exit 1; }
done

say "host: apt install bimproj-host"
in_root apt-get install -y -q --no-install-recommends "$(deb bimproj-host)" >> "$debs/package-test.log" 2>&1 ||
  { tail -30 "$debs/package-test.log" >&2; exit 1; }
in_root /usr/bin/bimproj --version
in_root /usr/bin/bimproj-sim setup /usr/share/bimproj/scenarios/lab.yaml --out /tmp/lab --daemon /usr/bin/bimprojd \
  > "$root/tmp/setup.json" || { say "FAIL: bimproj-sim setup"; exit 1; }
mapfile -t plan < <(python3 -c 'import json,sys; print("\n".join(json.load(open(sys.argv[1]))["plan_command"]))' "$root/tmp/setup.json")
[ "${plan[0]}" = /usr/bin/bimproj ] || { say "FAIL: the plan command runs ${plan[0]}, not the installed bimproj"; exit 1; }
in_root "${plan[@]}" > "$debs/package-test-plan.json" || { say "FAIL: bimproj plan on the lab model"; exit 1; }
in_root test -s /tmp/lab/plan/plan.json || { say "FAIL: no plan.json written"; exit 1; }
for page in man1/bimproj.1 man1/bimproj-sim.1; do
  in_root test -s /usr/share/man/$page.gz || { say "FAIL: no /usr/share/man/$page.gz"; exit 1; }
done

say "dev: apt install libbimproj-dev"
in_root apt-get install -y -q --no-install-recommends pkg-config "$(deb libbimproj-dev)" \
  >> "$debs/package-test.log" 2>&1 || { tail -30 "$debs/package-test.log" >&2; exit 1; }
in_root pkg-config --exists --print-errors bimproj || { say "FAIL: pkg-config does not find bimproj"; exit 1; }
say "OK: payload, host and dev packages install and work in a fresh Debian 12 minbase system (${SECONDS} s)"
