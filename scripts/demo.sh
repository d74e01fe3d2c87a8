#!/usr/bin/env bash
# Set up (idempotent) and run the main job on its defaults: the study's quick preset with hapticsim's guided
# setup (the shipped configuration "guided"; the paper-literal one is "paper": `hapticsim-train config show paper`)
# (demonstrations, every training run, evaluation in both conditions, tables and figures in results/quick/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/hapticsim-train reproduce --preset quick --config guided "$@"
