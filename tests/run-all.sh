#!/usr/bin/env bash
# Every test of celhull, from a fresh Debian machine with Rust: installs what it needs (a C++
# compiler, Mesa's software Vulkan, Xvfb, Node.js, Chromium, Blender with python3-numpy come
# from apt; the pinned npm packages are installed by the suites themselves), then runs
# formatting and lint checks, the Rust tests of both crates (the player's render on lavapipe),
# the Python package's tests (a venv; pip fetches maturin, pytest and Ray from PyPI) and the Ray
# example on a local cluster, the window check under Xvfb, the Blender add-on's tests and the
# real-viewer conformance suite (three.js, the Khronos renderer, Babylon.js, Blender). Exits
# non-zero on the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."

say() { printf '\n=== %s\n' "$*"; }
as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

# The shared third-party models: .ci/run sets CELHULL_MODELS; a developer checkout finds them
# beside the repo. Without them the corpus tests say so loudly (and fail under CI).
if [ -z "${CELHULL_MODELS:-}" ] && [ -f ../shared/models/MODELS.md ]; then
  export CELHULL_MODELS="$(cd ../shared/models && pwd)"
fi

say "system packages"
need=()
ls /usr/share/vulkan/icd.d/lvp_icd.*.json >/dev/null 2>&1 || need+=(mesa-vulkan-drivers)
command -v xvfb-run >/dev/null || need+=(xvfb xauth)
command -v import >/dev/null || need+=(imagemagick)
for lib in libxcursor1 libxi6 libxkbcommon-x11-0; do
  dpkg -s "$lib" >/dev/null 2>&1 || need+=("$lib")
done
command -v c++ >/dev/null || need+=(g++)   # meshopt builds meshoptimizer's C++
command -v node >/dev/null || need+=(nodejs npm)
command -v chromium >/dev/null || need+=(chromium)
# Blender's glTF importer needs numpy, which Debian's blender package does not pull in
command -v blender >/dev/null || need+=(blender)
dpkg -s python3-numpy >/dev/null 2>&1 || need+=(python3-numpy)
command -v make >/dev/null || need+=(make)       # the Makefile recipe of tests/batch.rs
command -v script >/dev/null || need+=(bsdutils) # a pseudo-terminal for the progress bar test
python3 -c 'import ensurepip, venv' 2>/dev/null || need+=(python3-venv) # the Python package's venv
if [ ${#need[@]} -gt 0 ]; then
  echo "installing: ${need[*]}"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${need[@]}"
else
  echo "all present"
fi

# lavapipe, the CPU Vulkan driver, for the player's tests and the window check.
mkdir -p -m 700 /tmp/celhull-xdg
export XDG_RUNTIME_DIR=/tmp/celhull-xdg WGPU_BACKEND=vulkan

# A cold build of both crates with their tests takes about 3.5 GB of target/; say so up front
# rather than failing mid-link with "No space left on device".
target_dir="${CARGO_TARGET_DIR:-target}"
mkdir -p "$target_dir"
free_kb=$(df -Pk "$target_dir" | awk 'NR == 2 { print $4 }')
if [ "${free_kb:-0}" -lt 4000000 ]; then
  echo "WARNING: only $((free_kb / 1024)) MiB free under $target_dir; a cold build needs about 3.5 GB"
fi

say "format and lint"
cargo fmt --all --check
cargo clippy --workspace --all-targets -q -- -D warnings

say "Rust tests (celhull and celhull-player)"
cargo test --workspace -q

# The binaries the tests just built (debug: a release build would double CI's compile time).
bin="$target_dir/debug"
work="$target_dir/run-all"
mkdir -p "$work"
"$bin/celhull" bake assets/knot.glb -o "$work/knot.outlined.glb" -q

# The Python package, as a user installs it (pip builds it with maturin, fetched by pip), in a
# fresh venv; a dev build like the binaries above (a release build would add minutes), which the
# tests compare with the debug CLI byte for byte. Also put into a folder for Blender's Python.
say "Python package (tools/python: pip install into a venv, pytest)"
t0=$SECONDS
venv="$target_dir/python-venv"
python3 -m venv --clear "$venv"
export MATURIN_PEP517_ARGS="--profile dev"
"$venv/bin/pip" install -q tools/python pytest
rm -rf "$work/blender-python"
"$venv/bin/pip" install -q --no-deps --target "$work/blender-python" tools/python
CELHULL_BIN="$bin/celhull" "$venv/bin/python" -m pytest tools/python/tests --ignore=tools/python/tests/test_ray.py -q
echo "Python package: $((SECONDS - t0)) s"

say "Ray (tools/python/examples/ray_bake.py on local clusters against the CLI batch)"
t0=$SECONDS
"$venv/bin/pip" install -q "ray==2.61.0"
CELHULL_BIN="$bin/celhull" "$venv/bin/python" -m pytest tools/python/tests/test_ray.py -q
unset MATURIN_PEP517_ARGS
echo "Ray: $((SECONDS - t0)) s"

say "celhull-player in a window (Xvfb)"
shot="$work/window.png"
log="$work/window.log"
rm -f "$shot" "$log"
BIN="$bin" WORK="$work" SHOT="$shot" LOG="$log" xvfb-run -a -s "-screen 0 1024x768x24" sh -c '
  "$BIN/celhull-player" "$WORK/knot.outlined.glb" --size 800x600 > "$LOG" 2>&1 &
  pid=$!
  sleep 15
  import -window root "$SHOT"
  kill $pid 2>/dev/null || true
  wait $pid 2>/dev/null || true'
grep -q "fps" "$log" || { cat "$log"; echo "the window printed no fps line"; exit 1; }
# The window (800x600 at the top left: Xvfb runs no window manager) must show the model: a
# window of background colour alone has no spread of values.
spread=$(convert "$shot" -crop 800x600+0+0 -colorspace gray -format '%[fx:standard_deviation]' info:)
awk -v s="$spread" 'BEGIN { exit !(s > 0.02) }' || { echo "the window screenshot is blank (spread $spread)"; exit 1; }
echo "window ok: $(tail -n 1 "$log"); screenshot $shot (spread $spread)"

say "Blender add-on (headless, Blender $(blender --version 2>/dev/null | head -n 1 | cut -d' ' -f2))"
t0=$SECONDS
tools/blender/tests/run.sh "$bin/celhull" "$work/blender-addon" --celhull-python "$work/blender-python"
echo "add-on tests: $((SECONDS - t0)) s"

say "real viewers: three.js, the Khronos Sample Renderer, Babylon.js and Blender (plain Eevee; Solid, Eevee, Cycles with the add-on)"
node --test tests/conformance/test/
t0=$SECONDS
node tests/conformance/run.mjs --celhull "$bin/celhull"
echo "conformance suite: $((SECONDS - t0)) s (per viewer: $target_dir/conformance/summary.md)"

say "all tests passed"
