#!/usr/bin/env bash
# Regenerates every figure of the paper's Results section into docs/figures/*.png:
# the FMUs (fmu-build), the stability maps, root loci and numerical-validation sweeps through the
# Rust API (study/examples/paper_maps.rs; the validation maps run each cell until its verdict is
# certain), then the plots and the FMU time histories with FMPy (examples/paper_figures.py), which
# also writes the measured numbers into the generated sections of docs/FIGURES.md and
# README.md. About 8-10 minutes on 2 idle cores.
#
#   scripts/figures.sh                     # everything
#   GRID=100 SIM_GRID=24 scripts/figures.sh  # coarser and faster
#   ONLY=pd_region,root_locus scripts/figures.sh
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
start=$(date +%s)
step() { printf '\n==> %s\n' "$*"; }

GRID=${GRID:-160}          # points per axis of the eigenvalue maps
SIM_GRID=${SIM_GRID:-100}  # points per axis of the simulated numerical-validation maps
MAPS=${MAPS:-target/paper_maps}
OUT=${OUT:-docs/figures}

step "cargo run --release -p fmu-build"
cargo run --release -p fmu-build
for f in target/fmu/MotionStageAlpha.fmu target/fmu/MotionStageBeta.fmu; do
    [[ -f "$f" ]] || { echo "missing $f after fmu-build" >&2; exit 1; }
done

step "stability maps, root loci, numerical-validation sweeps (study/examples/paper_maps.rs)"
cargo run --release -p study --example paper_maps -- --out "$MAPS" --grid "$GRID" --sim-grid "$SIM_GRID"

step "Python environment (.venv from tests/python/requirements.txt)"
source scripts/venv.sh
ensure_venv
PY=.venv/bin/python

step "figures (examples/paper_figures.py) -> $OUT"
args=(--maps "$MAPS" --fmu-dir target/fmu --out "$OUT" --doc docs/FIGURES.md --doc README.md)
if [[ -n "${ONLY:-}" ]]; then args+=(--only "$ONLY"); fi
"$PY" examples/paper_figures.py "${args[@]}"

echo
echo "figures.sh: done in $(( $(date +%s) - start )) s; PNGs in $OUT/"
