#!/usr/bin/env bash
# Runs the test suite in release (the CPU references are slow unoptimised), on lavapipe when no
# other Vulkan driver exists. Extra arguments go to `cargo test`, e.g.
#     bash .ci/test.sh --test gpu_context
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
echo "test.sh: WGPU_BACKEND=$WGPU_BACKEND WGPU_ADAPTER_NAME=${WGPU_ADAPTER_NAME:-<any>} CI=${CI:-<unset>}"
exec cargo test --release --workspace "$@"
