#!/usr/bin/env bash
# Runs an FMPy co-simulation of both FMUs (CS and ME, plus instantiate/state/free cycles) under
# valgrind memcheck and fails if any lost block was allocated from the FMU library.
#
#   scripts/leakcheck.sh            # builds the FMUs, makes a venv, runs, checks
#   LEAK_CYCLES=50 scripts/leakcheck.sh
#
# Output: target/leakcheck/valgrind.log (full report), summary on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
OUT=$ROOT/target/leakcheck
VENV=${LEAK_VENV:-$ROOT/target/leakcheck-venv}
CYCLES=${LEAK_CYCLES:-20}
FMU_DIR=${CARGO_TARGET_DIR:-$ROOT/target}/fmu
mkdir -p "$OUT"

command -v valgrind >/dev/null || { echo "leakcheck: valgrind not installed" >&2; exit 2; }

if [ -z "${LEAK_NO_BUILD:-}" ]; then
    cargo run --release -q -p fmu-build
fi
for f in MotionStageAlpha MotionStageBeta; do
    [ -f "$FMU_DIR/$f.fmu" ] || { echo "leakcheck: $FMU_DIR/$f.fmu missing" >&2; exit 2; }
done

if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install -q "fmpy==0.3.32" "numpy>=2.3"
fi

# PYTHONMALLOC=malloc lets memcheck see every Python allocation; the check below only counts
# loss records whose allocation stack passes through the FMU library.
PYTHONMALLOC=malloc valgrind --tool=memcheck --leak-check=full \
    --show-leak-kinds=definite,indirect,possible --num-callers=50 \
    --log-file="$OUT/valgrind.log" \
    "$VENV/bin/python" tests/python/leak_driver.py "$FMU_DIR" "$CYCLES" | tee "$OUT/driver.log"

python3 - "$OUT/valgrind.log" <<'PY'
import re, sys
log = open(sys.argv[1]).read()
# Loss records start with "N bytes in M blocks are <kind> lost in loss record i of n".
# A frame of the library: its file name, a Rust path of the crate, or an exported fmi2 function.
LIB = r"MotionStage(Alpha|Beta)\.so|motion_stage::|: fmi2[A-Z]\w* \(|(exports|core|mod|fmu_state)\.rs:\d+"
records = re.split(r"\n==\d+== \n", log)
ours = [r for r in records
        if re.search(r"are (definitely|indirectly|possibly) lost", r)
        and re.search(LIB, r)]
errors = [r for r in records
          if re.search(r"(Invalid (read|write|free)|uninitialised|Mismatched free)", r)
          and re.search(LIB, r)]
summary = re.findall(r"==\d+==\s+(definitely lost|indirectly lost|possibly lost|still reachable): (.*)", log)
print("valgrind leak summary of the whole process (Python included):")
for k, v in summary:
    print(f"  {k}: {v}")
print(f"loss records allocated from the FMU library: {len(ours)}")
print(f"memory errors in the FMU library: {len(errors)}")
for r in (ours + errors)[:10]:
    print(r)
sys.exit(1 if ours or errors else 0)
PY
