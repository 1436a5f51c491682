#!/usr/bin/env bash
# Renders the demo images into out/ (on lavapipe when no other Vulkan driver exists).
# Extra arguments go to the example.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
exec cargo run --release --example ftable_demo -- --out out/ftable "$@"
