#!/usr/bin/env bash
# A base image for docker/Dockerfile made from Debian's packages with debootstrap, for machines that
# reach a Debian mirror but no image registry. It stands in for python:3.11-slim: Debian bookworm's
# python3.11 in a venv at /opt/venv (first on PATH, so `python` and `pip` work as in the official
# image; Debian's own python refuses system-wide pip installs).
#
#   sudo docker/build-base.sh                 # -> localhost/navrl-base:bookworm (podman)
#   podman build --build-arg BASE=localhost/navrl-base:bookworm -f docker/Dockerfile -t navrl:cpu .
#
# Environment: NAVRL_BASE_IMAGE (tag), NAVRL_DEBIAN_MIRROR (default: this machine's apt mirror,
# else deb.debian.org), NAVRL_ENGINE (podman|docker). Needs root (debootstrap) and ~1 min.
set -euo pipefail

TAG=${NAVRL_BASE_IMAGE:-localhost/navrl-base:bookworm}
ENGINE=${NAVRL_ENGINE:-podman}
SUITE=bookworm
if [[ -z ${NAVRL_DEBIAN_MIRROR:-} ]]; then
  NAVRL_DEBIAN_MIRROR=$(sed -n 's/^URIs: *//p' /etc/apt/sources.list.d/debian.sources 2>/dev/null | head -n 1)
fi
MIRROR=${NAVRL_DEBIAN_MIRROR:-http://deb.debian.org/debian}

[[ $(id -u) == 0 ]] || { echo "build-base: needs root (debootstrap)" >&2; exit 1; }
missing=()
command -v debootstrap >/dev/null || missing+=(debootstrap)
command -v "$ENGINE" >/dev/null || missing+=("$ENGINE")
if ((${#missing[@]})); then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}" >/dev/null
fi

ROOTFS=$(mktemp -d /var/tmp/navrl-base.XXXXXX)
trap 'rm -rf "$ROOTFS"' EXIT
echo "build-base: debootstrap $SUITE from $MIRROR"
debootstrap --variant=minbase --include=python3,python3-venv,ca-certificates \
  "$SUITE" "$ROOTFS" "$MIRROR" >"$ROOTFS.log" 2>&1 \
  || { tail -n 20 "$ROOTFS.log" >&2; exit 1; }
rm -f "$ROOTFS.log"
chroot "$ROOTFS" python3 -m venv /opt/venv
# Smaller image: package caches and lists are rebuilt by `apt-get update` in any later layer.
rm -rf "$ROOTFS"/var/cache/apt/archives/*.deb "$ROOTFS"/var/lib/apt/lists/* "$ROOTFS"/tmp/*

tar --numeric-owner -C "$ROOTFS" -c . | "$ENGINE" import \
  --change 'ENV PATH=/opt/venv/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
  --change 'ENV LANG=C.UTF-8' \
  --change 'CMD ["python3"]' - "$TAG" >/dev/null
echo "build-base: $TAG ($("$ENGINE" image inspect --format '{{.Size}}' "$TAG" | numfmt --to=iec))"
