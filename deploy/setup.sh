#!/usr/bin/env bash
# Installs what myolive needs from Debian's packages, only what is missing (idempotent).
# Usage: deploy/setup.sh [--tests]   (--tests adds the test-only dependencies)
set -euo pipefail

packages=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev                      # all linear algebra
  libprotobuf-dev protobuf-compiler  # schema: model files, config, wire frames, REST JSON
  libboost-dev                       # Boost.Beast/Asio 1.74: HTTP and WebSocket server
  libpugixml-dev                     # XML: importing OpenSim .osim muscle data
  libsqlite3-dev                     # storage: sessions, trials, frames, users
  libpq-dev                          # the PostgreSQL archive's client (libpq)
  libsodium-dev                      # Argon2id password hashing, random tokens
  libssl-dev                         # TLS (HTTPS/WSS) through Boost.Asio
  nodejs $(command -v npm >/dev/null || echo npm)  # web client build (NodeSource's nodejs carries npm)
)
test_packages=(
  libgtest-dev libgmock-dev          # unit and integration tests
  libbenchmark-dev                   # tests/bench (built, not run by the tests)
  libsimbody-dev                     # independent cross-check of inverse dynamics
  clang libclang-rt-14-dev           # libFuzzer targets for the parsers (deploy/fuzz.sh)
  chromium                           # the web client's end-to-end test (headless, software GL)
  postgresql                         # a real archive server that the storage tests start (initdb, pg_ctl)
)
[[ "${1:-}" == "--tests" ]] && packages+=("${test_packages[@]}")

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "deploy/setup.sh: installing ${missing[*]}"
  sudo=""; [[ $(id -u) -ne 0 ]] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "deploy/setup.sh: all ${#packages[@]} packages present"
fi
