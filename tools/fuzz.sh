#!/usr/bin/env bash
# The long fuzz campaign: AFL++ (through cargo-afl, stable Rust) on celhull's three input
# targets (GLB, glTF JSON, OBJ+MTL: load, bake, write, strip, inspect), MINUTES each (default
# 30), all three at once. Seeds: assets/ and the small files of the shared corpus. Afterwards
# it prints executions, crashes and hangs per target and minimizes every crasher into
# tests/fuzz/<target>/ (run `cargo test -p celhull --test fuzz_regressions` on them).
#
#   tools/fuzz.sh [MINUTES]
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
minutes=${1:-30}
models=${CELHULL_MODELS:-$root/../shared/models}
as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

command -v clang >/dev/null || { as_root apt-get update -qq; as_root apt-get install -y --no-install-recommends clang llvm; }
command -v cargo-afl >/dev/null || cargo install cargo-afl --version 0.18.2
[ -d "$HOME/.local/share/afl.rs" ] || cargo afl config --build

cd tools/fuzz
cargo afl build --release
rm -rf seeds && mkdir -p seeds/glb seeds/gltf seeds/obj out
small() { [ "$(stat -c %s "$1")" -le 200000 ]; }
for f in "$root"/assets/*.glb "$root"/assets/*.vrm $(find "$models" -name '*.glb' -o -name '*.vrm' 2>/dev/null); do
  small "$f" && cp "$f" "seeds/glb/$(basename "$f")"
done
# glTF JSON seeds must be self-contained (the target's folder is empty): data: URIs only.
for f in $(find "$models" -name '*.gltf' 2>/dev/null); do
  if small "$f" && ! grep -q '"uri" *: *"[^d]' "$f"; then cp "$f" "seeds/gltf/$(basename "$f")"; fi
done
printf '{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"accessors":[{"componentType":5126,"count":3,"type":"VEC3","max":[1,1,0],"min":[0,0,0],"bufferView":0}],"bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}' > seeds/gltf/triangle.gltf
for f in "$root"/assets/*.obj $(find "$models" -name '*.obj' 2>/dev/null); do
  small "$f" || continue
  mtl="${f%.obj}.mtl"
  { cat "$f"; if [ -f "$mtl" ]; then printf '\0'; cat "$mtl"; fi; } > "seeds/obj/$(basename "$f")"
done

pids=()
for target in glb gltf obj; do
  dict=gltf.dict; [ $target = obj ] && dict=obj.dict
  RAYON_NUM_THREADS=1 AFL_NO_AFFINITY=1 AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_UI=1 \
    cargo afl fuzz -i "seeds/$target" -o "out/$target" -x "$dict" -t 10000 -V $((minutes * 60)) \
    "target/release/$target" > "out/$target.log" 2>&1 &
  pids+=($!)
done
for p in "${pids[@]}"; do wait "$p" || true; done

for target in glb gltf obj; do
  stats="out/$target/default/fuzzer_stats"
  get() { awk -F' *: *' -v k="$1" '$1 == k { print $2 }' "$stats"; }
  echo "$target: $(get execs_done) executions in $(get run_time) s, $(get corpus_count) paths, $(get saved_crashes) crashes, $(get saved_hangs) hangs"
  mkdir -p "$root/tests/fuzz/$target"
  for crash in out/$target/default/crashes/id:*; do
    [ -f "$crash" ] || continue
    name=$(basename "$crash" | cut -d, -f1 | tr ':' '-')
    cargo afl tmin -i "$crash" -o "$root/tests/fuzz/$target/$name" -- "target/release/$target" >/dev/null 2>&1 \
      || cp "$crash" "$root/tests/fuzz/$target/$name"
    echo "  minimized crasher: tests/fuzz/$target/$name"
  done
done
