#!/usr/bin/env bash
# The project's system dependencies from Mesa, in one apt call so that they come from one Mesa:
#   - a Vulkan driver for the ManiSkill tasks (tasks/maniskill/README.md): ManiSkill 3 / SAPIEN 3 need
#     a Vulkan device even for state-only CPU simulation (loading a scene builds render
#     materials). Without a GPU the CPU driver lavapipe (mesa-vulkan-drivers) provides one, but
#     it must be Mesa >= 23: Debian 12's Mesa 22.3 lacks descriptorBindingPartiallyBound and
#     SAPIEN says "failed to find a rendering device".
#   - EGL for the sim twins' wrist camera (tasks/twin/camera.py renders off-screen with Mesa's
#     llvmpipe through libegl1 / libegl-mesa0), which must match the Mesa (mesa-libgallium) the
#     Vulkan driver brought.
#   Debian 12 (bookworm): Mesa from bookworm-backports, through an apt source derived from the
#                         machine's own Debian source (same mirror URIs, suite bookworm-backports).
#   Debian 13+ (trixie):  the system Mesa (25) is new enough.
# Idempotent: does nothing when all of PACKAGES are installed and mesa-vulkan-drivers and
# libegl-mesa0 are Mesa >= 23. Run as root (or with sudo available).
set -euo pipefail

MIN_MESA=23
PACKAGES=(libvulkan1 mesa-vulkan-drivers libegl1 libegl-mesa0)
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi

installed_version() { dpkg-query -W -f='${Version}' "$1" 2>/dev/null || true; }

mesa_ok() {
    local p v
    for p in "${PACKAGES[@]}"; do [ -n "$(installed_version "$p")" ] || return 1; done
    for p in mesa-vulkan-drivers libegl-mesa0; do
        v="$(installed_version "$p")"
        dpkg --compare-versions "$v" ge "$MIN_MESA" || return 1
    done
}

mesa_versions() { echo "mesa-vulkan-drivers $(installed_version mesa-vulkan-drivers), libegl-mesa0 $(installed_version libegl-mesa0)"; }

if mesa_ok; then
    echo "mesa system deps: $(mesa_versions) already installed"
    exit 0
fi

if [ ! -r /etc/debian_version ]; then
    echo "mesa system deps: not a Debian system; install a Vulkan driver (Mesa >= $MIN_MESA lavapipe, or a GPU driver) and Mesa's EGL yourself" >&2
    exit 1
fi
debian_major="$(cut -d. -f1 /etc/debian_version)"

if [ "$debian_major" = 12 ]; then
    BACKPORTS=/etc/apt/sources.list.d/maniskill-bookworm-backports.sources  # name kept: machines set up before have it
    if ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
        # Find the machine's own source for suite "bookworm" (deb822 *.sources, else one-line sources.list).
        stanza=""
        for f in /etc/apt/sources.list.d/*.sources; do
            [ -r "$f" ] || continue
            stanza="$(awk '
                BEGIN { RS = ""; FS = "\n" }
                {
                    uris = ""; suites = ""; comps = ""; signed = ""; types = ""
                    for (i = 1; i <= NF; i++) {
                        line = $i
                        if (line ~ /^[ \t]*#/) continue
                        split(line, kv, ":"); key = kv[1]; val = substr(line, length(key) + 2)
                        gsub(/^[ \t]+|[ \t]+$/, "", val)
                        if (key == "URIs") uris = val
                        else if (key == "Suites") suites = " " val " "
                        else if (key == "Components") comps = val
                        else if (key == "Signed-By") signed = val
                        else if (key == "Types") types = val
                    }
                    if (suites ~ / bookworm / && types ~ /(^| )deb( |$)/ && uris != "") {
                        print "Types: deb"; print "URIs: " uris; print "Suites: bookworm-backports"
                        print "Components: " comps
                        if (signed != "") print "Signed-By: " signed
                        exit
                    }
                }' "$f")"
            [ -n "$stanza" ] && break
        done
        if [ -z "$stanza" ] && [ -r /etc/apt/sources.list ]; then
            # deb [options] URI bookworm components...
            stanza="$(awk '
                $1 == "deb" {
                    i = 2; opts = ""
                    if ($i ~ /^\[/) { while ($i !~ /\]$/) { opts = opts " " $i; i++ } opts = opts " " $i; i++ }
                    if ($(i + 1) == "bookworm") {
                        comps = ""; for (j = i + 2; j <= NF; j++) comps = comps (comps == "" ? "" : " ") $j
                        signed = ""; if (match(opts, /signed-by=[^] ]+/)) signed = substr(opts, RSTART + 10, RLENGTH - 10)
                        print "Types: deb"; print "URIs: " $i; print "Suites: bookworm-backports"; print "Components: " comps
                        if (signed != "") print "Signed-By: " signed
                        exit
                    }
                }' /etc/apt/sources.list)"
        fi
        if [ -z "$stanza" ]; then
            echo "mesa system deps: found no apt source for Debian bookworm to derive bookworm-backports from; add bookworm-backports yourself and rerun" >&2
            exit 1
        fi
        echo "mesa system deps: adding $BACKPORTS:"
        echo "$stanza" | sed 's/^/    /'
        echo "$stanza" | $SUDO tee "$BACKPORTS" >/dev/null
    fi
    $SUDO apt-get update
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends -t bookworm-backports "${PACKAGES[@]}"
elif [ "$debian_major" -ge 13 ] 2>/dev/null; then
    $SUDO apt-get update
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${PACKAGES[@]}"
else
    echo "mesa system deps: Debian $(cat /etc/debian_version) is not supported (need 12 with backports, or 13+)" >&2
    exit 1
fi

if ! mesa_ok; then
    echo "mesa system deps: after installing, $(mesa_versions): one is missing or older than Mesa $MIN_MESA" >&2
    exit 1
fi
echo "mesa system deps: $(mesa_versions) installed"
