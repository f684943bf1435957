#!/usr/bin/env bash
# Builds the browser client into web/dist: npm ci (only when node_modules is missing or older
# than the lock file), the TypeScript schema from proto/ (protoc + protoc-gen-es), a type check
# and the Vite build (skipped when dist is newer than every input).
# Usage: deploy/web.sh [--tests]   (--tests: then the Vitest unit tests and the end-to-end test
# in headless Chromium against build/bin/myolive; screenshots in build/web-e2e/)
set -euo pipefail
cd "$(dirname "$0")/../web"
tests=0
[[ "${1:-}" == "--tests" ]] && tests=1

if ! node -e 'const [a, b] = process.versions.node.split(".").map(Number); process.exit(a > 20 || (a === 20 && b >= 19) ? 0 : 1)' 2>/dev/null; then
  echo "deploy/web.sh: Node.js >= 20.19 is needed (found $(node --version 2>/dev/null || echo none)); Vite 8 requires it" >&2
  exit 1
fi

if [[ ! -f node_modules/.package-lock.json || package-lock.json -nt node_modules/.package-lock.json ]]; then
  echo "deploy/web.sh: npm ci"
  npm ci --no-audit --no-fund --loglevel=error
fi

bin=node_modules/.bin
if [[ -f dist/index.html && -z "$(find src index.html package-lock.json vite.config.ts tsconfig.json scripts ../proto \
      -newer dist/index.html -not -path 'src/gen/*' -print -quit)" ]]; then
  echo "deploy/web.sh: web/dist is up to date"
else
  node scripts/gen-proto.mjs
  "$bin/tsc" --noEmit -p .
  "$bin/vite" build --logLevel warn
  echo "deploy/web.sh: built web/dist"
fi

if ((tests)); then
  "$bin/vitest" run
  node e2e/live.e2e.mjs
fi
