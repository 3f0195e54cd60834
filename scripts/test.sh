#!/usr/bin/env bash
# The one test command: Rust formatting, lints and tests, the FMUs (native, then all platforms),
# then the Python suite. Needs Rust (cargo), Python 3.11 with venv, and apt (libtbb12, which
# ecospy loads, and the cross tools and Wine that scripts/platforms.sh installs).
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
for f in target/fmu/MotionStageAlpha.fmu target/fmu/MotionStageBeta.fmu \
         target/fmu/fmi3/MotionStageAlpha.fmu target/fmu/fmi3/MotionStageBeta.fmu; do
    [[ -f "$f" ]] || { echo "missing $f after fmu-build" >&2; exit 1; }
done

# The FMUs with all three platforms (scripts/platforms.sh installs the cross tools and Wine,
# then runs fmu-build --all-platforms): they replace the native ones in target/fmu, so every
# Python suite below runs on the glibc 2.17 linux64 binary, and test_platforms.py checks the
# win64 and darwin64 binaries. MOTION_STAGE_PLATFORMS=0 keeps the native FMUs and skips
# test_platforms.py.
pytest_skip=()
if [[ ${MOTION_STAGE_PLATFORMS:-1} == 0 ]]; then
    step "platform FMUs: skipped (MOTION_STAGE_PLATFORMS=0)"
    pytest_skip=(--ignore=tests/python/test_platforms.py)
else
    step "platform FMUs: bash scripts/platforms.sh --with-wine"
    platforms_start=$(date +%s)
    bash scripts/platforms.sh --with-wine
    echo "platform build: $(( $(date +%s) - platforms_start )) s"
fi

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

# libcosimpy's bundled libcosimc links against libatomic.so.1 and libstdc++.so.6 (usually
# there with gcc, which Rust's linker needs; installed here when missing).
step "libatomic1, libstdc++6"
if ! ldconfig -p | grep -q 'libatomic\.so\.1' || ! ldconfig -p | grep -q 'libstdc++\.so\.6'; then
    SUDO=""
    if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
    $SUDO apt-get update
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y libatomic1 libstdc++6
else
    echo "present"
fi

step "pytest tests/python"
# pytest exits 5 when it collects no tests: that counts as a failure here, like any non-zero code.
set +e
.venv/bin/python -m pytest tests/python -q "${pytest_skip[@]}"
rc=$?
set -e
if [[ $rc -eq 5 ]]; then
    echo "pytest collected no tests" >&2
fi
echo "total time: $(( $(date +%s) - start )) s"
exit "$rc"
