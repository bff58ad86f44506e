#!/usr/bin/env bash
# Regenerate BENCHMARKS.md at the repository root with every case and every installed peer
# (pip install -e ".[bench]" first). Takes a long while; CI does not run it.
set -euo pipefail
cd "$(dirname "$0")/.."
exec emran bench --out BENCHMARKS.md "$@"
