#!/usr/bin/env bash
# Builds the installable zip of the celhull Blender add-on (Edit > Preferences > Add-ons >
# Install, pick the zip, enable "celhull outlines"):
#   tools/blender-addon.sh [OUT.zip]      (default target/blender/celhull_blender.zip)
# The zip holds the package folder celhull_blender/ (bl_info for Blender 3.4-4.1, and
# blender_manifest.toml for 4.2+'s Install from Disk), nothing else; its bytes depend only on the
# sources (fixed timestamps and order), so the same sources give the same zip.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-${CARGO_TARGET_DIR:-target}/blender/celhull_blender.zip}"
mkdir -p "$(dirname "$out")"
python3 - "$out" <<'PY'
import os, sys, zipfile
out = sys.argv[1]
src = "tools/blender/celhull_blender"
files = sorted(
    os.path.join(d, f)
    for d, _, fs in os.walk(src)
    for f in fs
    if f.endswith((".py", ".toml")) and "__pycache__" not in d
)
if not any(f.endswith("__init__.py") for f in files):
    sys.exit(f"{src}/__init__.py is missing")
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for f in files:
        info = zipfile.ZipInfo(os.path.relpath(f, "tools/blender"), date_time=(2020, 1, 1, 0, 0, 0))
        info.compress_type = zipfile.ZIP_DEFLATED
        info.external_attr = 0o644 << 16
        with open(f, "rb") as fh:
            z.writestr(info, fh.read())
os.replace(tmp, out)
print(f"{out}: {len(files)} files")
PY
