#!/usr/bin/env bash
# The whole test suite: installs (pinned) what the tests need, then runs every test in release
# (physics and solvers are ~100x slower unoptimised, and release shares its build with the demo).
#
#   ./scripts/test.sh            # everything
#   ./scripts/test.sh -p foothold-protocol   # extra arguments go to `cargo test`
set -euo pipefail
cd "$(dirname "$0")/.."

# Python clients for the end-to-end tests: the Zenoh client a user would use, and the Rerun CLI
# that checks recordings independently. Pinned to the versions of the Rust crates.
venv=".venv"
if [ ! -x "$venv/bin/rerun" ] || [ ! -f "$venv/.foothold-pins" ] || ! cmp -s "$venv/.foothold-pins" scripts/requirements-test.txt; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check -r scripts/requirements-test.txt
  cp scripts/requirements-test.txt "$venv/.foothold-pins"
fi
export PATH="$PWD/$venv/bin:$PATH"
export FOOTHOLD_PYTHON="$PWD/$venv/bin/python"
# Keep the rerun CLI from writing to ~ (analytics, config).
export XDG_CONFIG_HOME="${XDG_CONFIG_HOME:-$PWD/target/xdg/config}"
export XDG_DATA_HOME="${XDG_DATA_HOME:-$PWD/target/xdg/data}"
mkdir -p "$XDG_CONFIG_HOME" "$XDG_DATA_HOME"
rerun analytics disable >/dev/null 2>&1 || true

cargo test --release --workspace --locked "$@"
