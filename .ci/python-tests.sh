#!/usr/bin/env bash
# The Python package in a fresh virtual environment: install it with the README's one command
# (`pip install ./python`, which builds the extension with maturin), add the test tools, and run
# `pytest python/tests`. The Ray sweep test needs `ray[tune]`; where it cannot be installed the
# test is skipped with that reason (shown by `-rs`), every other test still runs. Stable-Baselines3
# is not installed here (it pulls PyTorch, several GB): the tests marked `sb3` are skipped, and
# python/tests/test_sb3.py checks the SB3 adapter against SB3's VecEnv contract without it (run the
# marked ones where SB3 is installed: pip install "./python[sb3]" && pytest python/tests -m sb3).
#
# Usage: .ci/python-tests.sh [PYTEST ARGS...]     (PYTHON picks the interpreter, default python3)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

python="${PYTHON:-python3}"
stamp() { printf 'python-tests: %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"; }
venv="$(mktemp -d)/venv"
trap 'rm -rf "$(dirname "$venv")"' EXIT
stamp "fresh venv, pip install ./python"
"$python" -m venv "$venv"
pip=("$venv/bin/python" -m pip --disable-pip-version-check)
"${pip[@]}" install --quiet ./python
stamp "test tools (pytest, safetensors; ray[tune], tensorboard, onnxruntime, casadi where they install)"
"${pip[@]}" install --quiet "pytest>=7" "safetensors>=0.4"
# Optional test dependencies: where one cannot be installed, its tests are skipped with that reason.
for extra in "ray[tune]>=2.9" "tensorboard>=2.10" "onnxruntime>=1.15" "casadi>=3.6"; do
    if ! "${pip[@]}" install --quiet "$extra"; then
        echo "python-tests: $extra cannot be installed here; the tests that need it will be skipped" >&2
    fi
done
"$venv/bin/python" -c "import flyonic; print('flyonic', flyonic.__version__, 'from', flyonic.__file__)"
# The CLI comparison in test_evaluate.py uses the release binary built by the replay step if present.
if [[ -x target/release/flyonic ]]; then
    export FLYONIC_BIN="$PWD/target/release/flyonic"
fi
# The ctypes test of the C ABI uses the library built by the C ABI step.
if [[ -f target/release/libflyonic.so ]]; then
    export FLYONIC_CAPI_LIB="$PWD/target/release/libflyonic.so"
fi
stamp "pytest python/tests"
set +e
"$venv/bin/python" -m pytest python/tests -rs "$@"
rc=$?
set -e
if [[ $rc -eq 5 ]]; then
    echo "python-tests: pytest collected no tests in python/tests" >&2
fi
exit $rc
