#!/usr/bin/env bash
# Installs a software Vulkan driver (Mesa's lavapipe) when no Vulkan driver is present, so the
# GPU tests and the demo run on a machine without a GPU. Idempotent: does nothing when an ICD
# manifest already exists. Needs root (or sudo) and apt-get (Debian/Ubuntu) only when installing.
set -euo pipefail

icds=(/usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json)
found=()
for icd in "${icds[@]}"; do
    [[ -e "$icd" ]] && found+=("$icd")
done

if ((${#found[@]} > 0)); then
    echo "install-deps: Vulkan driver present (${found[*]}); nothing to install."
    exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
    echo "install-deps: no Vulkan driver found and no apt-get; install a Vulkan driver" \
        "(Mesa lavapipe: mesa-vulkan-drivers) by hand." >&2
    exit 1
fi

sudo=()
if [[ "$(id -u)" != 0 ]]; then
    if command -v sudo >/dev/null 2>&1; then
        sudo=(sudo)
    else
        echo "install-deps: no Vulkan driver found; run as root to install" \
            "mesa-vulkan-drivers libvulkan1." >&2
        exit 1
    fi
fi

echo "install-deps: no Vulkan driver found; installing mesa-vulkan-drivers libvulkan1 (lavapipe)."
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends mesa-vulkan-drivers libvulkan1
echo "install-deps: installed:" /usr/share/vulkan/icd.d/*.json
