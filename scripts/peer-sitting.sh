#!/bin/bash
# One sitting of caustic against Mitsuba 3 on cornell-box-cg21 (256x256,
# SPP samples per pixel, each seed in turn, the two renderers alternating):
# time, samples/s and relMSE against the shipped 8192-spp reference, plain
# and after 16x16 block averaging.
#
#   scripts/peer-sitting.sh CAUSTIC_BINARY PYTHON SPP SEED... [> log]
#
# PYTHON is a Python with mitsuba==3.9.1 installed; DRJIT_LIBLLVM_PATH must
# name an LLVM library (see scripts/mitsuba_time.py). ../shared must be
# beside the repository.
set -euo pipefail
BIN=$(realpath "$1"); PY=$2; SPP=$3; shift 3
HERE=$(cd "$(dirname "$0")" && pwd)
SHARED=$HERE/../../shared
REF=$SHARED/references/cornell-box-cg21/cornell-box.ref.exr
SCENE=$SHARED/datasets/cornell-box-cg21/cornell-box.xml
TWIN=$SHARED/references/cornell-box-cg21/mitsuba-scene
OUT=$(mktemp -d)
for s in "$@"; do
  (cd "$TWIN" && "$PY" "$HERE/mitsuba_time.py" cornell-box.mitsuba.xml "$SPP" "$OUT/mitsuba-$s.exr" "$s")
  "$BIN" compare "$OUT/mitsuba-$s.exr" "$REF" --blocks 16
  "$BIN" render "$SCENE" --size 256x256 --spp "$SPP" --seed "$s" --out "$OUT/caustic-$s.exr" 2>&1 | tail -1
  "$BIN" compare "$OUT/caustic-$s.exr" "$REF" --blocks 16
done
echo "images in $OUT"
