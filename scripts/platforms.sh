#!/usr/bin/env bash
# Installs the cross tools that `fmu-build --all-platforms` needs on Debian 12, then (unless
# --install-only) builds both FMUs with the linux64, win64 and darwin64 binaries:
#
#   bash scripts/platforms.sh                 install, then cargo run --release -p fmu-build -- --all-platforms
#   bash scripts/platforms.sh --install-only  install only
#   bash scripts/platforms.sh --with-wine     also install what tests/python/test_platforms.py runs
#                                             (Wine; qemu-user and ARM64 glibc for the FMI 3.0
#                                             aarch64-linux binary; binutils for the export checks)
#
# apt (Debian): rustc-web, cargo-web, rust-web-src (Rust with its standard library's source, for
# -Zbuild-std), gcc-mingw-w64-x86-64 (Windows linker), llvm (llvm-lipo, llvm-nm, llvm-objdump,
# llvm-objcopy), lld-16 (ld64.lld, the macOS linker).
# PyPI, in target/cross-tools (a venv): cargo-zigbuild and ziglang (the linker for glibc 2.17
# and libSystem.tbd, the stub of the macOS system library that ld64.lld links against).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

install_only=0
wine=0
for a in "$@"; do
    case $a in
        --install-only) install_only=1 ;;
        --with-wine) wine=1 ;;
        *) echo "unknown argument $a" >&2; exit 2 ;;
    esac
done

packages=(rustc-web cargo-web rust-web-src gcc-mingw-w64-x86-64 llvm lld-16)
if [[ $wine == 1 ]]; then packages+=(wine64 qemu-user libc6-arm64-cross binutils); fi
missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if (( ${#missing[@]} )); then
    SUDO=""
    if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
    echo "apt-get install ${missing[*]}"
    $SUDO apt-get update -q
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
else
    echo "apt packages present: ${packages[*]}"
fi

tools=target/cross-tools
want="cargo-zigbuild==0.24.0 ziglang==0.17.1"
if [[ ! -x $tools/bin/cargo-zigbuild || "$(cat "$tools/.pins" 2>/dev/null)" != "$want" ]]; then
    rm -rf "$tools"
    python3 -m venv "$tools"
    # shellcheck disable=SC2086
    "$tools/bin/python" -m pip install --quiet --disable-pip-version-check $want
    echo "$want" > "$tools/.pins"
fi
echo "$tools: $want"

if [[ $install_only == 0 ]]; then
    cargo run --release -p fmu-build -- --all-platforms
fi
