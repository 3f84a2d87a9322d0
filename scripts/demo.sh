#!/usr/bin/env bash
# The README's main job: set up (idempotent), then replay the bundled bag through the suite.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((1 + $$ % 100))}"
OUT="${TRACKVIB_DEMO_OUT:-trackvib-demo-out}"
if [[ -e "$OUT" && $# -eq 0 ]]; then OUT="$OUT-$(date +%Y%m%d-%H%M%S)"; fi
exec "$ROOT/.venv/bin/trackvib" demo --out "$OUT" "$@"
