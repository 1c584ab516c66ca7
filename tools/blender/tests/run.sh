#!/usr/bin/env bash
# Headless tests of the celhull Blender add-on (tools/blender/celhull_blender), with the real
# celhull binary:  tools/blender/tests/run.sh CELHULL_BIN [WORK_DIR] [--only NAME] [--celhull-python DIR]
# (DIR: the celhull Python package, `pip install --target DIR tools/python`, for the in-process
# re-bake; without it that path is not tested, which fails under CI).
# Builds the add-on's zip, installs it into a temporary user-scripts folder (never the user's own)
# and runs test_addon.py in `blender -b --factory-startup --python-exit-code 1`, under xvfb-run
# when there is no display (Eevee and Workbench need OpenGL).
set -euo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
[ $# -ge 1 ] || { echo "usage: $0 CELHULL_BIN [WORK_DIR] [--only NAME] [--celhull-python DIR]" >&2; exit 2; }
bin="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
shift
work="${CARGO_TARGET_DIR:-$root/target}/blender-addon-tests"
if [ $# -ge 1 ] && [ "${1#--}" = "$1" ]; then work="$1"; shift; fi
mkdir -p "$work"
work="$(cd "$work" && pwd)"
zip="$work/celhull_blender.zip"
"$root/tools/blender-addon.sh" "$zip" >/dev/null
scripts="$(mktemp -d /tmp/celhull-blender-scripts.XXXXXX)"
trap 'rm -rf "$scripts"' EXIT
run=(blender -b --factory-startup --python-exit-code 1 --python "$root/tools/blender/tests/test_addon.py" --
     --zip "$zip" --celhull "$bin" --knot "$root/assets/knot.glb" --work "$work/renders" "$@")
if [ -z "${DISPLAY:-}" ]; then run=(xvfb-run -a -s "-screen 0 1280x1024x24" "${run[@]}"); fi
log="$work/blender.log"
if BLENDER_USER_SCRIPTS="$scripts" "${run[@]}" > "$log" 2>&1; then status=0; else status=$?; fi
# the tests' own lines (Blender's render progress stays in the log)
grep -E '^(ok |FAIL|   |Traceback|  File|    |[A-Za-z]*Error|blender add-on tests|  - )' "$log" || true
[ "$status" = 0 ] || { echo "blender add-on tests failed (exit $status); full log: $log"; exit 1; }
