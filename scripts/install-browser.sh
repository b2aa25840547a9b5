#!/bin/sh
# Install Debian's Chromium for the browser tests (tests/test_labelling_browser.py).
# Idempotent: does nothing when /usr/bin/chromium exists. Needs root (or sudo).
# Playwright drives this system browser; `playwright install` is never used.
set -eu

if [ -x /usr/bin/chromium ]; then
    echo "chromium already installed: $(/usr/bin/chromium --version 2>/dev/null || echo /usr/bin/chromium)"
    exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    SUDO="sudo"
fi

export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends chromium fonts-dejavu-core
/usr/bin/chromium --version
