#!/usr/bin/env bash
# Regenerates every figure of the paper's Results section into docs/figures/*.png:
# the FMUs (fmu-build), the stability maps, root loci and numerical-validation sweeps through the
# Rust API (examples/paper_maps.rs), then the plots and the FMU time histories with FMPy
# (examples/paper_figures.py). About 3-5 minutes on 2 cores.
#
#   scripts/figures.sh                     # everything
#   GRID=100 SIM_GRID=24 scripts/figures.sh  # coarser and faster
#   ONLY=pd_region,root_locus scripts/figures.sh
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
start=$(date +%s)
step() { printf '\n==> %s\n' "$*"; }

GRID=${GRID:-160}          # points per axis of the eigenvalue maps
SIM_GRID=${SIM_GRID:-48}   # points per axis of the simulated numerical-validation maps
MAPS=${MAPS:-target/paper_maps}
OUT=${OUT:-docs/figures}

step "cargo run --release -p fmu-build"
cargo run --release -p fmu-build
for f in target/fmu/MotionStageAlpha.fmu target/fmu/MotionStageBeta.fmu; do
    [[ -f "$f" ]] || { echo "missing $f after fmu-build" >&2; exit 1; }
done

step "stability maps, root loci, numerical-validation sweeps (examples/paper_maps.rs)"
cargo run --release --example paper_maps -- --out "$MAPS" --grid "$GRID" --sim-grid "$SIM_GRID"

# Python: the test venv when it already has the figure packages, else .venv-figures from the
# pinned requirements (rebuilt when they change).
step "Python environment"
PYTHON=${PYTHON:-python3}
if [[ -x .venv/bin/python ]] && .venv/bin/python -c "import matplotlib, fmpy, scipy" 2>/dev/null; then
    PY=.venv/bin/python
    echo "using .venv"
else
    reqs=(tests/python/requirements.txt tests/python/requirements-figures.txt)
    want="$( (cat "${reqs[@]}"; "$PYTHON" --version) | sha256sum | cut -d' ' -f1)"
    stamp=.venv-figures/.requirements-hash
    if [[ ! -x .venv-figures/bin/python || ! -f "$stamp" || "$(cat "$stamp")" != "$want" ]]; then
        rm -rf .venv-figures
        "$PYTHON" -m venv .venv-figures
        .venv-figures/bin/python -m pip install --quiet --disable-pip-version-check --upgrade pip
        for r in "${reqs[@]}"; do
            .venv-figures/bin/python -m pip install --quiet --disable-pip-version-check -r "$r"
        done
        echo "$want" > "$stamp"
    fi
    PY=.venv-figures/bin/python
    echo "using .venv-figures"
fi

step "figures (examples/paper_figures.py) -> $OUT"
args=(--maps "$MAPS" --fmu-dir target/fmu --out "$OUT")
if [[ -n "${ONLY:-}" ]]; then args+=(--only "$ONLY"); fi
"$PY" examples/paper_figures.py "${args[@]}"

echo
echo "figures.sh: done in $(( $(date +%s) - start )) s; PNGs in $OUT/"
