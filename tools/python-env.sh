#!/usr/bin/env bash
# Makes `import airlane` work for your own scripts from any directory: a virtual environment on
# Debian's Python (with its numpy, via --system-site-packages) whose path file points at the built
# module. Usage: tools/python-env.sh VENV_DIR [BUILD_DIR]   then   VENV_DIR/bin/python my_script.py
set -euo pipefail
venv="${1:?usage: $0 VENV_DIR [BUILD_DIR]}"
build="$(cd "$(dirname "$0")/.." && pwd)/${2:-build}"
[ -f "$build/python/airlane/__init__.py" ] || { echo "error: $build/python/airlane: not built (run tools/quickstart.sh run or cmake --build $build)" >&2; exit 1; }
/usr/bin/python3 -m venv --system-site-packages "$venv"
site="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
echo "$build/python" > "$site/airlane.pth"
echo "ok: $venv/bin/python imports airlane from $build/python"
