#!/usr/bin/env bash
# Side-by-side benchmark: our integrator (Rust API), our FMU through a native C loop, FMPy CS,
# FMPy ME + CVode, SciPy solve_ivp, diffsol and our FMU's Model Exchange interface under native
# SUNDIALS CVODE on the same scenarios; writes BENCHMARKS.md.
#
#   bash scripts/bench.sh            default run (about 10 minutes on 2 cores)
#   bash scripts/bench.sh --profile  also profiles (b) with callgrind (adds a few minutes)
#
# Environment: BENCH_REPS (least timed runs, default 5), BENCH_FULL=1 (every scenario and every
# tolerance for every SciPy method), BENCH_SCENARIOS=a,b (only these), BENCH_SLOW_S (default 5),
# BENCH_LIMIT_S (default 30), BENCH_VENV (default .venv-bench), BENCH_SKIP=e,f (skip groups;
# g is the masters that set values before every step, `fmu_cs_native --masters`; h the FMI 3.0
# library against the FMI 2.0 one in the native loop, `fmu3_vs_fmu2`; i the native C Model
# Exchange master on CVODE, benchmarks/cvode/cvode_me.c, which needs Debian's libsundials-dev:
# installed with apt-get when missing, sudo when not root, and compiled here with cc, outside
# the Cargo workspace). BENCH_SUNDIALS=DIR compiles (i) against the SUNDIALS installed under
# DIR (DIR/include, DIR/lib) instead: Debian 12's libsundials 6.4.1 is built without
# optimization (its code is -O0): the same runs take 2.5-5x as long as with an -O2 build.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
OUT=${BENCH_OUT:-$ROOT/target/bench}
VENV=${BENCH_VENV:-$ROOT/.venv-bench}
SKIP=",${BENCH_SKIP:-},"
PROFILE=0
[[ "${1:-}" == "--profile" ]] && PROFILE=1
export BENCH_OUT=$OUT
mkdir -p "$OUT/results"
rm -f "$OUT"/results/*.json "$OUT"/masters.md

step() { echo; echo "== [$((SECONDS / 60))m$((SECONDS % 60))s] $*"; }
run_group() { [[ "$SKIP" != *",$1,"* ]]; }

step "Python environment ($VENV)"
if [[ ! -x "$VENV/bin/python" ]]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q -r benchmarks/python/requirements.txt
PY="$VENV/bin/python"

step "Build: FMUs (fmu-build) and the benchmark runners (release)"
cargo run --release -q -p fmu-build
cargo build --release -q -p benchmarks --bins --example diffsol_runs
BIN=$ROOT/target/release

if run_group i; then
  step "SUNDIALS CVODE and the native Model Exchange master"
  SUNDIALS_FLAGS=()
  if [[ -n ${BENCH_SUNDIALS:-} ]]; then
    SUNDIALS_FLAGS=(-I"$BENCH_SUNDIALS/include" -L"$BENCH_SUNDIALS/lib" -Wl,-rpath,"$BENCH_SUNDIALS/lib")
    export BENCH_SUNDIALS_BUILD="$BENCH_SUNDIALS"
  else
    if [[ ! -f /usr/include/cvode/cvode.h ]] || ! ldconfig -p | grep -q 'libsundials_cvode\.so '; then
      SUDO=""
      if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
      $SUDO apt-get update
      $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y libsundials-dev
    fi
    export BENCH_SUNDIALS_BUILD="Debian libsundials-dev $(dpkg-query -W -f '${Version}' libsundials-dev 2>/dev/null)"
  fi
  cc -O2 -std=c11 -Wall -Wextra "${SUNDIALS_FLAGS[@]}" -o "$OUT/cvode_me" benchmarks/cvode/cvode_me.c \
    -lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixdense -lsundials_sunlinsoldense -ldl -lm
fi

step "Extract the FMUs to $OUT/fmu"
"$PY" - "$OUT/fmu" <<'PYEOF'
import sys, zipfile, shutil, pathlib
dest = pathlib.Path(sys.argv[1])
for fmu in sorted(pathlib.Path("target/fmu").glob("*.fmu")):
    d = dest / fmu.stem
    shutil.rmtree(d, ignore_errors=True)
    zipfile.ZipFile(fmu).extractall(d)
    print("  ", fmu, "->", d)
PYEOF

step "Reference (our implicit method, rtol 1e-11)"
"$BIN/reference"

cd benchmarks/python
if run_group a; then step "a: Rust API"; "$BIN/rust_api"; fi
if run_group b; then step "b: FMU Co-Simulation, native C loop (dlopen)"; "$BIN/fmu_cs_native"; fi
if run_group g; then step "g: masters setting values before every doStep (beta)"; "$BIN/fmu_cs_native" --masters; fi
if run_group h; then step "h: FMI 3.0 against FMI 2.0, native C loop at 1 kHz"; "$BIN/fmu3_vs_fmu2"; fi
if run_group f; then step "f: diffsol"; "$BIN/examples/diffsol_runs"; fi
if run_group i; then step "i: native CVODE, Model Exchange (dlopen)"; BENCH_CVODE_ME="$OUT/cvode_me" "$PY" cvode_runs.py; fi
if run_group c; then step "c: FMPy Co-Simulation"; "$PY" fmpy_runs.py c; fi
if run_group d; then step "d: FMPy Model Exchange + CVode"; "$PY" fmpy_runs.py d; fi
if run_group e; then step "e: SciPy solve_ivp"; "$PY" scipy_runs.py; fi

if [[ $PROFILE == 1 ]]; then
  step "Profile of b with callgrind"
  cd "$ROOT"
  bash scripts/profile_cs.sh
  cd benchmarks/python
fi

step "Report"
"$PY" report.py
