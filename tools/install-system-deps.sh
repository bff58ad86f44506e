#!/usr/bin/env bash
# What the test suite needs from the system, not from PyPI: Debian's headless Chromium, which
# tests/docs/test_browser.py drives to look at the docs site and the reports, and clang, whose
# libFuzzer tests/export/test_export_fuzz.py runs on the C library (its seeded harness needs only gcc).
# Idempotent; run as root or with sudo available (the README's test command runs it).
set -euo pipefail
missing=()
[ -x /usr/bin/chromium ] || missing+=(chromium)
command -v clang >/dev/null || missing+=(clang)
if [ ${#missing[@]} -eq 0 ]; then
    exit 0
fi
echo "installing the system packages the tests need: ${missing[*]}" >&2
sudo=""
if [ "$(id -u)" -ne 0 ]; then
    sudo="sudo"
fi
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}"
