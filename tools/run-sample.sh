#!/usr/bin/env bash
# The main job on a bundled sample, from a fresh Debian machine with Rust: bake the outline into
# assets/knot.glb, render the result headless (bands on and off) and benchmark it against the
# plain model on Mesa's software Vulkan. Everything it writes goes to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

need=()
ls /usr/share/vulkan/icd.d/lvp_icd.*.json >/dev/null 2>&1 || need+=(mesa-vulkan-drivers)
command -v c++ >/dev/null || need+=(g++)   # meshopt builds meshoptimizer's C++
if [ ${#need[@]} -gt 0 ]; then
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${need[@]}"
fi
mkdir -p -m 700 /tmp/celhull-xdg
export XDG_RUNTIME_DIR=/tmp/celhull-xdg WGPU_BACKEND=${WGPU_BACKEND:-vulkan}

cargo build --release -q -p celhull -p celhull-player
bin="${CARGO_TARGET_DIR:-target}/release"
mkdir -p out
"$bin/celhull" bake assets/knot.glb -o out/knot.outlined.glb
"$bin/celhull" inspect out/knot.outlined.glb
"$bin/celhull-player" out/knot.outlined.glb --shot out/knot-bands.png --size 800x600
"$bin/celhull-player" out/knot.outlined.glb --shot out/knot-plain.png --size 800x600 --bands off
echo "wrote out/knot.outlined.glb, out/knot-bands.png and out/knot-plain.png"
"$bin/celhull-player" bench out/knot.outlined.glb --size 300x300 --frames 300
