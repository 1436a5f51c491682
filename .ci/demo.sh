#!/usr/bin/env bash
# Renders the paper's scenes into out/paper_scenes (three fog scenes, two environment-light
# scenes and a contact sheet), on lavapipe when no other Vulkan driver exists. Extra arguments
# go to the example (e.g. --width 256 --height 256).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
exec cargo run --release --example paper_scenes -- --out out/paper_scenes "$@"
