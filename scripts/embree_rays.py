#!/usr/bin/env python3
"""Embree's rates on the ray-kernel bench's own ray sets, through Mitsuba 3.

    cargo bench --bench rays -- [MESH.obj ...] --dump DIR
    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so \\
        VENV/bin/python scripts/embree_rays.py DIR/STEM [--threads 2] [--reps 5]

reads STEM.tris.f32 (9 f32 per triangle) and STEM.{0,1,2}.rays.f32 (7 f32
per ray: origin, direction, t_max) as `benches/rays.rs --dump` writes them,
builds a Mitsuba 3 scene of that triangle soup (`llvm_ad_rgb`: Embree) and
prints, as the bench does, build Mtris/s and Mrays/s for the primary set
(`ray_intersect_preliminary`, coherent), the incoherent set (the same, not
coherent) and the any-hit set (`ray_test`): medians of `--reps` timed runs
after one warm-up run that compiles the kernel, per wall second and per
CPU second times the thread count (the bench's steadier second table).
The hit counts beside them should be close to the bench's (`hits wide
...`): the two tracers disagree only on rays grazing an edge.
"""

import argparse
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("stem")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=5)
    a = ap.parse_args()

    import drjit as dr
    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")
    dr.set_thread_count(a.threads)

    verts = np.fromfile(a.stem + ".tris.f32", dtype=np.float32).reshape(-1, 3)
    n = len(verts) // 3

    def build():
        mesh = mi.Mesh("soup", vertex_count=len(verts), face_count=n)
        p = mi.traverse(mesh)
        p["vertex_positions"] = mi.Float(verts.ravel())
        p["faces"] = mi.UInt32(np.arange(len(verts), dtype=np.uint32))
        p.update()
        t = time.perf_counter()
        scene = mi.load_dict({"type": "scene", "soup": mesh})
        return scene, time.perf_counter() - t

    builds = [build() for _ in range(a.reps + 1)]
    scene = builds[-1][0]
    build_s = float(np.median([b[1] for b in builds[1:]]))
    print(f"{a.stem}: {n} triangles, {a.threads} threads; build {n / build_s / 1e6:.2f} Mtris/s")

    names = ["primary", "incoherent closest", "incoherent any-hit"]
    for i, name in enumerate(names):
        r = np.fromfile(f"{a.stem}.{i}.rays.f32", dtype=np.float32).reshape(-1, 7)
        o = mi.Point3f(r[:, 0], r[:, 1], r[:, 2])
        d = mi.Vector3f(r[:, 3], r[:, 4], r[:, 5])
        maxt = mi.Float(r[:, 6])
        dr.eval(o, d, maxt)

        def trace():
            ray = mi.Ray3f(o, d)
            ray.maxt = maxt
            if i < 2:
                hit = scene.ray_intersect_preliminary(ray, coherent=(i == 0)).is_valid()
            else:
                hit = scene.ray_test(ray)
            t, c = time.perf_counter(), time.process_time()
            count = dr.count(hit)
            dr.eval(count)
            dr.sync_thread()
            hits = int(count[0] if hasattr(count, "__len__") else count)
            return time.perf_counter() - t, time.process_time() - c, hits

        runs = [trace() for _ in range(a.reps + 1)]
        wall = float(np.median([w for w, _, _ in runs[1:]]))
        cpu = float(np.median([c for _, c, _ in runs[1:]]))
        m = len(r) / 1e6
        print(
            f"  {name}: {m / wall:.2f} Mrays/s wall, {m / (cpu / a.threads):.2f} per CPU second x threads"
            f" (medians of {a.reps}); {runs[-1][2]} hits of {len(r)}"
        )


if __name__ == "__main__":
    main()
