#!/usr/bin/env bash
# The README's test command: set everything up from nothing (scripts/setup.sh, idempotent),
# then run the whole test suite with real rclpy on an isolated loopback ROS domain.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
cd "$ROOT"
export ROS_PYTHON_CHECK_FIELDS=1 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((1 + $$ % 100))}"
exec "$ROOT/.venv/bin/python" -m pytest -p no:cacheprovider "$@"
