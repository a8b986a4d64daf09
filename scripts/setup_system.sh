#!/usr/bin/env bash
# Installs the system packages SAPIEN needs to render on the CPU: Mesa's lavapipe Vulkan
# driver, which must come from Debian's bookworm-backports suite (bookworm's own Mesa is too
# old for SAPIEN: it lacks VK_KHR_external_semaphore_fd). The backports entry is derived from
# the system's existing Debian sources entry, so no host name is written here. Also Xvfb, a
# virtual display, on which the tests open the optional SAPIEN viewer window.
# Idempotent: does nothing when a recent enough driver and Xvfb are already installed.
set -euo pipefail

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

mesa_ok() {
    local v
    v=$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || true)
    [ -n "$v" ] && dpkg --compare-versions "$v" ge 24.3 && dpkg -s libvulkan1 >/dev/null 2>&1
}

if mesa_ok && command -v Xvfb >/dev/null 2>&1; then
    exit 0
fi

codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-bookworm}")
backports="/etc/apt/sources.list.d/${codename}-backports.sources"
if [ ! -f "$backports" ]; then
    # Take the URI of the main Debian entry (deb822 or one-line format).
    uri=""
    if [ -f /etc/apt/sources.list.d/debian.sources ]; then
        uri=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources)
    fi
    if [ -z "$uri" ] && [ -f /etc/apt/sources.list ]; then
        uri=$(awk '$1=="deb" && $0 !~ /security/ {for (i=2;i<=NF;i++) if ($i ~ /^[a-z]+:\/\//) {print $i; exit}}' /etc/apt/sources.list)
    fi
    if [ -z "$uri" ]; then
        echo "setup: cannot find a Debian sources entry to derive ${codename}-backports from" >&2
        exit 1
    fi
    printf 'Types: deb\nURIs: %s\nSuites: %s-backports\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
        "$uri" "$codename" | $SUDO tee "$backports" >/dev/null
fi

export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
if ! mesa_ok; then
    $SUDO apt-get install -y -qq -t "${codename}-backports" libvulkan1 mesa-vulkan-drivers >/dev/null
fi
command -v Xvfb >/dev/null 2>&1 || $SUDO apt-get install -y -qq xvfb >/dev/null
mesa_ok || { echo "setup: mesa-vulkan-drivers >= 24.3 did not install" >&2; exit 1; }
