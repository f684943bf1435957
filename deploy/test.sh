#!/usr/bin/env bash
# Second README command: install what is missing (with test dependencies), build, run every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh --tests
bash deploy/build.sh -DMYOLIVE_TESTS=ON
# The parsers of outside input, fuzzed for crashes (a short run; longer: FUZZ_SECONDS=600).
FUZZ_SECONDS="${FUZZ_SECONDS:-15}" bash deploy/fuzz.sh
ctest --test-dir build --output-on-failure --timeout 600 -j "$(nproc)"
# The web client: unit tests, then the browser end-to-end test against build/bin/myolive.
bash deploy/web.sh --tests
