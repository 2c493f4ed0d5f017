#!/bin/sh
# Adaptive supersampling against POV-Ray's (docs/speed-and-parity.md, "Adaptive supersampling"):
# the laboratory box (tests/scenes/povray/cornell.pov, the built-in `cornell` written for
# POV-Ray 3.7) at 512x512, POV-Ray's adaptive method +A0.1 +AM2 +R3 against whitted's adaptive
# family, each measured against its own renderer's converged image with 1024 samples a pixel
# (whitted: its CPU at 1024 stratified samples; POV-Ray: 4096x4096 with +AM1 +A0 +R4, 16
# jittered samples a pixel, averaged over 8x8 blocks). Rays are camera, secondary and shadow
# rays: for POV-Ray its "Rays" plus its "Shadow Ray Tests", which give exactly whitted's count
# on this scene at 1 sample. Run from the repository root with the release binary built:
#   sh tests/peers/povray_adaptive.sh [OUT_DIR]
# Needs povray (Debian's povray, built with OpenEXR), python3 with numpy and OpenEXR.
set -eu
out=${1:-/tmp/povray-adaptive}
mkdir -p "$out"
whitted=${WHITTED:-target/release/whitted}
pov=tests/scenes/povray/cornell.pov
stats() { tr '\r' '\n' <"$1" | awk '/^Rays:/ {r = $2} /^Shadow Ray Tests:/ {s = $4} END {print r + s}'; }
seconds() { tr '\r' '\n' <"$1" | awk '/Render Time:/ {getline; print}' | head -1; }

# POV-Ray's converged image, then its adaptive render (2 threads, no display).
povray +I"$pov" +O"$out/pov_ref.exr" +FE +W4096 +H4096 -D +WT2 +AM1 +A0.0 +R4 >"$out/pov_ref.log" 2>&1
t0=$(date +%s.%N)
povray +I"$pov" +O"$out/pov_adaptive.exr" +FE +W512 +H512 -D +WT2 +A0.1 +AM2 +R3 >"$out/pov_adaptive.log" 2>&1
t1=$(date +%s.%N)
python3 - "$out" "$(stats "$out/pov_adaptive.log")" "$t0" "$t1" <<'PY'
import sys, numpy as np, OpenEXR
out, rays, t0, t1 = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
def read(p):
    f = OpenEXR.File(p)
    ch = f.channels()
    if "RGB" in ch:
        return np.asarray(ch["RGB"].pixels, dtype=np.float64)
    return np.stack([np.asarray(ch[c].pixels, dtype=np.float64) for c in "RGB"], axis=-1)
ref = read(f"{out}/pov_ref.exr").reshape(512, 8, 512, 8, 3).mean(axis=(1, 3))
img = read(f"{out}/pov_adaptive.exr")
ref, img = np.clip(ref, 0, 1), np.clip(img, 0, 1)
d = np.abs(ref - img)
rmse = np.sqrt((d ** 2).mean())
over = (d.max(axis=-1) > 1 / 255).mean()
print(f"povray  +A0.1 +AM2 +R3  512x512: {rays} rays, RMSE {rmse:.3e} against its own 1024-sample image, "
      f"{100 * over:.3f}% of pixels over 1/255, {t1 - t0:.2f} s whole process")
PY
# whitted's sample counts and adaptive family at the same size, against its own reference.
"$whitted" bench cornell --width 512 --height 512 --runs 1 --families samples,adaptive \
  --csv "$out/whitted.csv" --plot "$out/whitted.png" 2>&1 | grep -E 'adaptive|samples|equal'
