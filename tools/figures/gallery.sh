#!/usr/bin/env bash
# Regenerates the figure gallery of docs/FIGURES.md in docs/figures/: the figures of the default
# run (`hil run`, 11,400 s) and of two short campaigns (table4 and table6, every run cut to
# 1800 s with --duration), one of each kind of figure they write. About three minutes on two
# cores. Run from the repository's root.
#
#   tools/figures/gallery.sh            HIL: the binary [target/release/hil]; JOBS [2]
set -euo pipefail
hil=${HIL:-target/release/hil}
jobs=${JOBS:-2}
out=docs/figures
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$hil" run --out "$work/run" >/dev/null
"$hil" campaign --preset table4 --duration 1800 --jobs "$jobs" --out "$work/table4" >/dev/null
"$hil" campaign --preset table6 --duration 1800 --jobs "$jobs" --out "$work/table6" >/dev/null
mkdir -p "$out"
rm -f "$out"/*.png
for f in offset thrust motions footprint spectra; do
    cp "$work/run/$f.png" "$out/run_$f.png"
done
cp "$work/table4/polar_offset.png" "$work/table4/offset_obrc_vs_pid.png" "$out/"
cp "$work/table6/entry_max_offset.png" "$work/table6/entry_bow_path_error.png" "$out/"
ls -l "$out"
