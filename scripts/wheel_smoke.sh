#!/usr/bin/env bash
# The wheel as a user installs it: for each Python version given (default 3.10 3.13, from the
# machine's pyenv), a fresh virtual environment gets the wheel with EXTRA (default rl) from
# the package index, then scripts/wheel_smoke.py runs in it from a temporary directory outside
# the checkout, with a PATH holding only the venv and the system (no cargo, no rustc) and no
# FLAGELLUM_ROOT. Prints each install's time and the venv's size; fails on the first error.
# WHEEL_SMOKE_EXTRA=envs installs [envs] (no torch: the learned policies are checked, not run).
#
#   scripts/wheel_smoke.sh dist/flagellum-0.2.0-cp310-abi3-*.whl [3.10 3.13 ...]
set -euo pipefail

wheel=$(realpath "${1:?usage: wheel_smoke.sh WHEEL [PYTHON_VERSION ...]}")
shift
versions=("$@")
[ ${#versions[@]} -gt 0 ] || versions=(3.10 3.13)
extra=${WHEEL_SMOKE_EXTRA:-rl}
here=$(cd "$(dirname "$0")" && pwd)
pyroot=$(pyenv root 2>/dev/null || echo "$HOME/.pyenv")
clean_path=/usr/local/bin:/usr/bin:/bin

for v in "${versions[@]}"; do
	# The newest installed patch release of $v (3.10 -> 3.10.13), not 3.100.
	py=$(ls -d "$pyroot"/versions/"$v".* 2>/dev/null | sort -V | tail -1)/bin/python
	[ -x "$py" ] || { echo "wheel_smoke: no Python $v under $pyroot/versions" >&2; exit 1; }
	work=$(mktemp -d /tmp/flagellum-wheel-smoke-XXXXXX)
	trap 'rm -rf "$work"' EXIT
	echo "== Python $v ($py): a fresh venv, pip install $(basename "$wheel")[$extra]"
	t0=$(date +%s)
	"$py" -m venv "$work/venv"
	# No Rust toolchain on PATH: an abi3 wheel needs none (pip would fail to build an sdist).
	env -u FLAGELLUM_ROOT PATH="$work/venv/bin:$clean_path" \
		"$work/venv/bin/pip" install --quiet --only-binary flagellum "$wheel[$extra]"
	t1=$(date +%s)
	echo "   installed in $((t1 - t0)) s; venv $(du -sh "$work/venv" | cut -f1)"
	mkdir "$work/cwd"
	(cd "$work/cwd" && env -u FLAGELLUM_ROOT PATH="$work/venv/bin:$clean_path" WHEEL_SMOKE_EXTRA="$extra" \
		"$work/venv/bin/python" "$here/wheel_smoke.py")
	echo "   Python $v: smoke passed in $(($(date +%s) - t1)) s"
	rm -rf "$work"
	trap - EXIT
done
