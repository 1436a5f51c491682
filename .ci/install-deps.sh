#!/usr/bin/env bash
# Installs what the tests, examples and demo need beyond the Rust toolchain, on Debian/Ubuntu:
# - a software Vulkan driver (Mesa's lavapipe) when no Vulkan driver is present, so the GPU
#   tests and the demo run on a machine without a GPU;
# - a C++ compiler when there is none (the `nv-flip` dev-dependency builds NVIDIA's FLIP from
#   C++ source for the image regression tests);
# - Xvfb when it is missing (`tests/viewer.rs` opens the viewer's window on an X server of its
#   own, and fails under CI=true without one).
# Idempotent: installs nothing that is already there. Needs root (or sudo) and apt-get only
# when installing.
set -euo pipefail

packages=()

icds=(/usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json)
found=()
for icd in "${icds[@]}"; do
    [[ -e "$icd" ]] && found+=("$icd")
done
if ((${#found[@]} > 0)); then
    echo "install-deps: Vulkan driver present (${found[*]})."
else
    echo "install-deps: no Vulkan driver found; will install mesa-vulkan-drivers libvulkan1 (lavapipe)."
    packages+=(mesa-vulkan-drivers libvulkan1)
fi

if command -v c++ >/dev/null 2>&1 || command -v g++ >/dev/null 2>&1; then
    echo "install-deps: C++ compiler present."
else
    echo "install-deps: no C++ compiler found; will install g++ (for nv-flip)."
    packages+=(g++)
fi

if command -v Xvfb >/dev/null 2>&1; then
    echo "install-deps: Xvfb present."
else
    echo "install-deps: no Xvfb found; will install xvfb (for the viewer's window test)."
    packages+=(xvfb)
fi

if ((${#packages[@]} == 0)); then
    exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
    echo "install-deps: missing ${packages[*]} and no apt-get; install them by hand." >&2
    exit 1
fi

sudo=()
if [[ "$(id -u)" != 0 ]]; then
    if command -v sudo >/dev/null 2>&1; then
        sudo=(sudo)
    else
        echo "install-deps: run as root to install ${packages[*]}." >&2
        exit 1
    fi
fi

export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${packages[@]}"
echo "install-deps: installed ${packages[*]}."
