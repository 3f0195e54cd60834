#!/usr/bin/env bash
# Time per step (fmi2DoStep and one fmi2GetReal, the loop timed as a whole) of the same C master
# (tests/platform/master.c) on the win64 DLL under Wine and on the linux64 library, from the FMUs
# in target/fmu (built by scripts/platforms.sh):
# System beta, 10 s at 1 kHz, defaults and limit-cycle gains; median of BENCH_REPS runs (5).
# Wine is not Windows: only the ratio means something. Needs scripts/platforms.sh --with-wine.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
REPS=${BENCH_REPS:-5}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
gcc -O2 -std=c99 -Wall -o "$T/master" tests/platform/master.c -ldl
x86_64-w64-mingw32-gcc -O2 -std=c99 -Wall -D__USE_MINGW_ANSI_STDIO=1 -o "$T/master.exe" tests/platform/master.c
x86_64-w64-mingw32-gcc -O2 -shared -o "$T/bcryptprimitives.dll" tests/platform/bcryptprimitives.c \
    tests/platform/bcryptprimitives.def -ladvapi32
(cd "$T" && python3 -m zipfile -e "$OLDPWD/target/fmu/MotionStageBeta.fmu" beta)
guid=$(grep -o 'guid="[^"]*"' "$T/beta/modelDescription.xml" | cut -d'"' -f2)
vr() { grep -o "name=\"$1\" valueReference=\"[0-9]*\"" "$T/beta/modelDescription.xml" | grep -o '[0-9]*"$' | tr -d '"'; }
outs="$(vr q_t),$(vr e)"
export WINEPREFIX=$T/wineprefix WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml=" MASTER_TIMING=1
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
for scenario in default limit_cycle; do
    sets=-
    [[ $scenario == limit_cycle ]] && sets="$(vr k_p)=650000,$(vr k_i)=1000000,$(vr k_d)=20"
    for platform in linux64 win64; do
        for _ in $(seq "$REPS"); do
            if [[ $platform == linux64 ]]; then
                "$T/master" "$T/beta/binaries/linux64/MotionStageBeta.so" "$guid" cs 0.001 10000 "$sets" "$outs" 2>&1 >/dev/null
            else
                # In $T: the DLL's imports are looked up in the current folder, where the
                # bcryptprimitives stand-in is (LoadLibraryEx with an altered search path).
                (cd "$T" && /usr/lib/wine/wine64 "$T/master.exe" "Z:${T//\//\\}\\beta\\binaries\\win64\\MotionStageBeta.dll" \
                    "$guid" cs 0.001 10000 "$sets" "$outs" 2>&1 >/dev/null)
            fi
        done | tr -d '\r' | grep -o '[0-9.e+-]*$' | median > "$T/$scenario.$platform"
    done
    lin=$(cat "$T/$scenario.linux64")
    win=$(cat "$T/$scenario.win64")
    echo "beta_$scenario: linux64 $lin s, win64 (Wine) $win s per step, ratio win64/linux64 $(python3 -c "print(f'{$win/$lin:.2f}')")"
done
