#!/usr/bin/env bash
# Veach's figure 10.3 for any scene: one image per BDPT strategy (s, t),
# weighted (its share of the MIS combination) and unweighted (the strategy
# alone, an estimate of every path of its length it can make), for paths
# of up to DEPTH scattering events.
#
#   scripts/bdpt-strategies.sh SCENE OUTDIR [DEPTH=3] [SPP=64] [SIZE=160x120]
#
# Writes OUTDIR/s<S>-t<T>-weighted.png and -unweighted.png (EXPOSURE=stops
# brightens them), and
# OUTDIR/strategies.md, a table of them (rows: path length, columns: s).
# Each image is one render with `debug_strategies=S,T`; the weighted ones
# of a depth sum to the bdpt image of exactly that depth. Uses the release
# build: `cargo build --release && cargo build --release -p bdpt` first.
set -euo pipefail
scene=$1 out=$2 depth=${3:-3} spp=${4:-64} size=${5:-160x120}
bin=${CAUSTIC:-target/release/caustic}
mkdir -p "$out"
md="$out/strategies.md"
{
  echo "| depth | $(for s in $(seq 0 $((depth + 1))); do printf 's = %s | ' "$s"; done)"
  echo "|---|$(for _ in $(seq 0 $((depth + 1))); do printf -- '---|'; done)"
} > "$md"
for d in $(seq 0 "$depth"); do
  row="| $d |"
  for s in $(seq 0 $((depth + 1))); do
    t=$((d + 2 - s))
    # (1, 1) is not a strategy: a light point seen directly is the camera's (0, 2).
    if [ "$t" -lt 1 ] || { [ "$s" -eq 1 ] && [ "$t" -eq 1 ]; }; then
      row="$row |"
      continue
    fi
    for mode in weighted unweighted; do
      unweighted=false
      [ "$mode" = unweighted ] && unweighted=true
      "$bin" render "$scene" --plugin bdpt --integrator bdpt --max-depth "$d" --spp "$spp" --size "$size" \
        --set "debug_strategies=$s,$t" --set "debug_unweighted=$unweighted" \
        --exposure "${EXPOSURE:-0}" -o "$out/s$s-t$t-$mode.png" > /dev/null
      rm -f "$out/s$s-t$t-$mode.exr"
    done
    row="$row ![s=$s t=$t](s$s-t$t-weighted.png) ![unweighted](s$s-t$t-unweighted.png) |"
  done
  echo "$row" >> "$md"
done
echo "wrote $md"
