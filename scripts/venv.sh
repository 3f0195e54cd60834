#!/usr/bin/env bash
# Sourced by scripts/test.sh and scripts/figures.sh: makes .venv from the pinned
# tests/python/requirements.txt, and re-creates it whenever that file or the Python changes.
ensure_venv() {
    local python=${PYTHON:-python3}
    local req=tests/python/requirements.txt
    local want stamp=.venv/.requirements-hash
    want="$( (sha256sum "$req" | cut -d' ' -f1; "$python" --version) | sha256sum | cut -d' ' -f1)"
    if [[ ! -x .venv/bin/python || ! -f "$stamp" || "$(cat "$stamp")" != "$want" ]]; then
        rm -rf .venv
        "$python" -m venv .venv
        .venv/bin/python -m pip install --quiet --disable-pip-version-check --upgrade pip
        .venv/bin/python -m pip install --quiet --disable-pip-version-check -r "$req"
        echo "$want" > "$stamp"
    else
        echo ".venv up to date"
    fi
}
