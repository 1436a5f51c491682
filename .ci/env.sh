# Sourced by test.sh and demo.sh: installs lavapipe if needed and sets the environment the
# GPU code expects. Every variable keeps a value the caller already set.
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo_root"

bash .ci/install-deps.sh

# Mesa's Vulkan loader complains ("XDG_RUNTIME_DIR is invalid") without one.
if [[ -z "${XDG_RUNTIME_DIR:-}" ]]; then
    XDG_RUNTIME_DIR="$(mktemp -d "${TMPDIR:-/tmp}/crepuscular-xdg.XXXXXX")"
    chmod 0700 "$XDG_RUNTIME_DIR"
    export XDG_RUNTIME_DIR
fi
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
