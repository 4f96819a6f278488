"""Times one Mitsuba 3 render, for equal-spp comparisons with caustic.

    python scripts/mitsuba_time.py SCENE.xml SPP OUT.exr [SEED] [VARIANT]

Renders 16 spp first (the LLVM variants compile their kernels then), then
SPP spp with SEED (default 0), and prints the second render's time and
samples/s. VARIANT defaults to llvm_ad_rgb, which needs
DRJIT_LIBLLVM_PATH set to an LLVM library (Debian's libllvm19:
/usr/lib/x86_64-linux-gnu/libLLVM-19.so). Install with
`pip install mitsuba==3.9.1` in a venv.
"""
import sys
import time

import drjit as dr
import mitsuba as mi


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    scene_path, spp, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else 0
    mi.set_variant(sys.argv[5] if len(sys.argv) > 5 else "llvm_ad_rgb")
    scene = mi.load_file(scene_path)
    dr.eval(mi.render(scene, spp=16, seed=seed + 1000))
    start = time.time()
    img = mi.render(scene, spp=spp, seed=seed)
    dr.eval(img)
    dr.sync_thread()
    secs = time.time() - start
    mi.util.write_bitmap(out, img)
    w, h = scene.sensors()[0].film().size()
    print(f"mitsuba {mi.variant()} {scene_path} {w}x{h} {spp} spp seed {seed}: {secs:.2f} s, "
          f"{w * h * spp / secs / 1e6:.3f} Msamples/s")


if __name__ == "__main__":
    main()
