#!/usr/bin/env bash
# Profiles (b), the native Co-Simulation loop over the FMU's C functions, with callgrind:
# beta defaults, 10 s at 1 kHz and at 10 kHz. Writes target/bench/profile/{callgrind.*,summary.md}.
# Builds the library and the runner with the `profiling` profile (release code with debug
# information; the shipped release binary is stripped) and runs the extracted FMUs of
# scripts/bench.sh with that library in place of the shipped one.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${BENCH_OUT:-$(pwd)/target/bench}
export BENCH_OUT=$OUT
P=$OUT/profile
mkdir -p "$P"
cargo build --profile profiling -q --lib -p motion-stage
cargo build --profile profiling -q -p benchmarks --bin fmu_cs_native
for id in MotionStageAlpha MotionStageBeta; do
  mkdir -p "$P/fmu/$id/binaries/linux64"
  cp "$OUT/fmu/$id/modelDescription.xml" "$P/fmu/$id/"
  cp target/profiling/libmotion_stage.so "$P/fmu/$id/binaries/linux64/$id.so"
done
export BENCH_FMU_DIR=$P/fmu
# Shorter file names in the listings.
clean() { sed -E 's#\[[^]]*\]##; s#/rustc/[0-9a-f]+/library/#std/#; s#/root/.cargo/registry/src/[^/]+/##; s#'"$(pwd)"'/##'; }
{
  echo "valgrind --tool=callgrind on \`fmu_cs_native --profile beta_default H 1\` (cargo profile \`profiling\`; one run of 10 s, rtol 1e-6)."
  echo "Self cost = instructions executed in the function itself (Ir), share of the total."
  for H in 0.001 0.0001; do
    valgrind --tool=callgrind --callgrind-out-file="$P/callgrind.$H" \
      target/profiling/fmu_cs_native --profile beta_default "$H" 1 >/dev/null 2>"$P/valgrind.$H.log"
    echo
    echo "Communication step $H s, top self costs:"
    echo
    echo '```'
    callgrind_annotate "$P/callgrind.$H" 2>/dev/null > "$P/self.$H.txt" || true
    grep -E '^\s*[0-9,]+ \(' "$P/self.$H.txt" | sed -n 1,13p | clean || true
    echo '```'
    echo
    echo "Inclusive costs of the FMI entry points and the integrator:"
    echo
    echo '```'
    callgrind_annotate --inclusive=yes "$P/callgrind.$H" 2>/dev/null > "$P/inclusive.$H.txt" || true
    grep -E '^\s*[0-9,]+ \(' "$P/inclusive.$H.txt" | grep -E ' src/(fmi2|instance|solver)/' \
      | grep -E 'fmi2DoStep|fmi2GetReal|fmi2Instantiate|integrate_to|model_description::guid|Instance::check' \
      | sed -n 1,8p | clean || true
    echo '```'
  done
} > "$P/summary.md"
cat "$P/summary.md"
