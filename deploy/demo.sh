#!/usr/bin/env bash
# First README command: install what is missing, build, run the main job: the server on a
# synthetic subject from the virtual lab (loopback only, no login). Ctrl-C stops it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh
bash deploy/build.sh
exec build/bin/myolive serve --demo "$@"
