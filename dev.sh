#!/usr/bin/env bash
# Set-up and entry points from a fresh clone (idempotent):
#   ./dev.sh main          create .venv if missing, install the project, run the main job
#   ./dev.sh test [ARGS]   create .venv if missing, install the project with [test], run pytest
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

VENV=.venv
# Our solves are many small BLAS calls; OpenBLAS threads only contend for the two cores
# (a 1e4 dot product took 4 ms threaded against 3 µs on one thread on this machine).
export OPENBLAS_NUM_THREADS=${OPENBLAS_NUM_THREADS:-1}
MAIN_SCENARIO=scenarios/paper/fig19b_dynamics_leo_thermal.toml
# The install leaves compiling the bytecode to the first import (--no-compile below). An
# environment that sets PYTHONDONTWRITEBYTECODE (this machine's does) would then compile numpy,
# scipy, numba, matplotlib and distributed from source in every process of every run: imports
# 2.1 s instead of 0.75 s, the main job with its twin 20.6 s instead of 15.6 s (2026-12-22).
# The commands run here write it, into .venv and this clone's __pycache__ (ignored by git).
unset PYTHONDONTWRITEBYTECODE
# the main job runs beside its twin, nudged by 1e-7, so that its summary carries its own
# predictability horizon (docs/predictability.md)
MAIN_SETTINGS=(--set ensemble.members=2)

find_python() {
    local candidate
    for candidate in python3.13 python3.12 python3.11 python3; do
        if command -v "$candidate" >/dev/null 2>&1 &&
            "$candidate" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
            echo "$candidate"
            return 0
        fi
    done
    echo "dev.sh: Python >= 3.11 not found on PATH" >&2
    return 1
}

# A C compiler: each FMU's linux64 binary (fmus/shim.c) is compiled when the FMUs are built.
need_compiler() {
    if ! command -v cc >/dev/null 2>&1 && ! command -v gcc >/dev/null 2>&1; then
        echo "dev.sh: no C compiler; installing Debian's gcc" >&2
        apt-get update -qq && apt-get install -y -qq gcc >/dev/null
    fi
}

# Install the project (editable) with the extras "$1"; skipped while pyproject.toml is unchanged.
install() {
    local extras=$1 stamp="$VENV/.installed$1"
    if [[ ! -x $VENV/bin/python ]]; then
        local python
        python=$(find_python)
        "$python" -m venv "$VENV"
    fi
    if [[ ! -f $stamp || pyproject.toml -nt $stamp ]]; then
        # --no-compile: Python compiles the bytecode of a module when it is first imported;
        # pip compiling every installed file first (scipy, matplotlib, dask, ...) took 19 of
        # the install's 43 s of CPU from pip's cache (2026-12-22)
        "$VENV/bin/python" -m pip install --quiet --no-compile --disable-pip-version-check \
            -e ".$extras"
        touch "$stamp"
    fi
}

case "${1:-}" in
    main)
        need_compiler
        install ""
        "$VENV/bin/ssps" run "$MAIN_SCENARIO" "${MAIN_SETTINGS[@]}"
        ;;
    test)
        shift
        need_compiler
        install "[test]"
        "$VENV/bin/python" -m pytest -q "$@"
        ;;
    *)
        echo "usage: ./dev.sh main | ./dev.sh test [pytest arguments]" >&2
        exit 2
        ;;
esac
