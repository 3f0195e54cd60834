#!/usr/bin/env bash
# The one test command: Rust formatting, lints and tests, the FMUs, then the Python suite.
# Needs Rust (cargo), Python 3.11 with venv, and apt (for libtbb12, which ecospy loads).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
start=$(date +%s)

step() { printf '\n==> %s\n' "$*"; }

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo test"
cargo test --workspace

step "cargo run --release -p fmu-build"
cargo run --release -p fmu-build
for f in target/fmu/MotionStageAlpha.fmu target/fmu/MotionStageBeta.fmu; do
    [[ -f "$f" ]] || { echo "missing $f after fmu-build" >&2; exit 1; }
done

# The shipped FMUs: linux64 (glibc 2.17), win64 and darwin64 in each, replacing the native-only
# ones above; the Python suite below runs on these. Installs the cross tools and Wine first.
step "bash scripts/platforms.sh --with-wine (fmu-build --all-platforms)"
platforms_start=$(date +%s)
bash scripts/platforms.sh --with-wine
echo "all-platform build: $(( $(date +%s) - platforms_start )) s"

step "Python environment (.venv from tests/python/requirements.txt)"
source scripts/venv.sh
ensure_venv

# ecospy's native library links against libtbb.so.12 (Debian package libtbb12).
step "libtbb12"
if ! ldconfig -p | grep -q 'libtbb\.so\.12'; then
    SUDO=""
    if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
    $SUDO apt-get update
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y libtbb12
else
    echo "present"
fi

step "pytest tests/python"
# pytest exits 5 when it collects no tests: that counts as a failure here, like any non-zero code.
set +e
.venv/bin/python -m pytest tests/python -q
rc=$?
set -e
if [[ $rc -eq 5 ]]; then
    echo "pytest collected no tests" >&2
fi
echo "total time: $(( $(date +%s) - start )) s"
exit "$rc"
