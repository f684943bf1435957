#!/usr/bin/env bash
# First README command: install what is missing, build, run the main job.
# (`myolive serve --demo` once the server lands; until then the most complete job there is.)
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh
bash deploy/build.sh
exec build/bin/myolive model info "$@"
