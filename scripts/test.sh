#!/usr/bin/env bash
# The README's test command: set everything up from nothing (scripts/setup.sh, idempotent),
# then run the whole test suite with real rclpy on an isolated loopback ROS domain.
#   scripts/test.sh            everything
#   scripts/test.sh --fast     the in-process lane (-m "not slow"): under 2 minutes
#   scripts/test.sh -m "process and not quiet_only" --under-load test/ros
#                              the cross-process tests with a CPU hog on every core
# Any other arguments go to pytest. The tests run on every core (pytest-xdist: one worker
# per core and one more, each with its own ROS domain, see test/conftest.py; the extra
# worker computes while the others wait on DDS, child processes and real-time streams;
# under --under-load one per core); `-n 0` runs them in one process, `-n N` on N workers.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
cd "$ROOT"
# The rendered-report tests need a headless Chromium and pdftotext (Debian's
# chromium-headless-shell and poppler-utils; a browser download from the internet does not
# work here). Install what is missing when apt can; otherwise those tests skip and say why.
missing=()
if ! command -v chromium-headless-shell >/dev/null 2>&1 && ! command -v chromium >/dev/null 2>&1; then
    missing+=(chromium-headless-shell)
fi
command -v pdftotext >/dev/null 2>&1 || missing+=(poppler-utils)
if [ ${#missing[@]} -gt 0 ] && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "test: installing ${missing[*]} for the rendered-report tests" >&2
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        "${missing[@]}"; } >/dev/null 2>&1 || \
        echo "test: could not install ${missing[*]} (the report tests will skip)" >&2
fi
export ROS_PYTHON_CHECK_FIELDS=1 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((1 + $$ % 100))}"
# on every core: one worker per core and one more (one per core under the CPU hog), whole
# modules to each, the longest first (the order test/conftest.py gives); a later -n or
# --dist of the caller wins
cores="$(nproc 2>/dev/null || echo 2)"
workers=$((cores + 1))
for a in "$@"; do [ "$a" = "--under-load" ] && workers="$cores"; done
args=(-n "$workers" --dist loadfile --no-loadscope-reorder)
for a in "$@"; do
    if [ "$a" = "--fast" ]; then args+=(-m "not slow"); else args+=("$a"); fi
done
exec "$ROOT/.venv/bin/python" -m pytest -p no:cacheprovider ${args[@]+"${args[@]}"}
