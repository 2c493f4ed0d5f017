#!/usr/bin/env python3
"""Renders the scenes that `whitted bench --meshes --export DIR` writes with Mitsuba 3 (LLVM
backend) and a Whitted integrator of whitted's rules (Phong with shadow rays to point lights,
mirror and refraction by Snell's law with total internal reflection, shadows not blocked by
materials that do not block them), and prints each scene's render time: the median of RUNS
renders after a warm-up that compiles the kernels, scene loading excluded, as whitted's bench
excludes its BVH build. Not part of the test suite (Mitsuba is not a dependency); for
side-by-side speed comparisons:

    pip install mitsuba; apt-get install libllvm19
    whitted bench --meshes --width 257 --height 256 --export /tmp/meshes
    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so \\
        python3 tests/peers/mitsuba_whitted.py /tmp/meshes [RUNS]
"""
import json
import os
import statistics
import sys
import time

import drjit as dr
import mitsuba as mi

mi.set_variant("llvm_ad_rgb")
from mitsuba import Bool, Color3f, Float, Ray3f, UInt32  # noqa: E402

KINDS = {"diffuse": 0, "mirror": 1, "refractive": 2}


def load(folder):
    desc = json.load(open(os.path.join(folder, "scene.json")))
    # What this integrator does not model: fresnel = true (two rays per hit) and min_weight.
    if any(m.get("fresnel") for m in desc["materials"]) or desc.get("min_weight", 0) > 0:
        sys.exit(f"{folder}: fresnel materials and min_weight are not supported here")
    shapes = {}
    for i, m in enumerate(desc["materials"]):
        # The material's index rides in the red reflectance of a diffuse BSDF, the shading
        # itself is the integrator's.
        shapes[f"s{i}"] = {
            "type": "obj",
            "filename": os.path.join(folder, m["file"]),
            "face_normals": True,
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [(i + 0.5) / 256, 0, 0]}},
        }
    c = desc["camera"]
    to_world = mi.ScalarTransform4f().look_at(origin=c["position"], target=c["look_at"], up=c["up"])
    scene = mi.load_dict(
        {
            "type": "scene",
            "sensor": {
                "type": "perspective",
                "fov": c["fov"],
                "fov_axis": "y",
                "to_world": to_world,
                "film": {"type": "hdrfilm", "width": desc["width"], "height": desc["height"],
                         "rfilter": {"type": "box"}, "pixel_format": "rgb"},
                "sampler": {"type": "independent", "sample_count": desc["samples"]},
            },
            **shapes,
        }
    )
    return desc, scene


class Whitted(mi.SamplingIntegrator):
    def __init__(self, props, desc):
        super().__init__(props)
        self.desc = desc
        ms = desc["materials"]
        col = lambda key, k: Float([m[key][k] for m in ms])  # noqa: E731
        self.kind = UInt32([KINDS[m["kind"]] for m in ms])
        self.color = [col("color", k) for k in range(3)]
        self.tint = [col("tint", k) for k in range(3)]
        self.ka = Float([m["ambient"] for m in ms])
        self.kd = Float([m["diffuse"] for m in ms])
        self.ks = Float([m["specular"] for m in ms])
        self.n = Float([m["shininess"] for m in ms])
        self.ior = Float([m["ior"] for m in ms])
        self.shadow = Bool([m["shadow"] for m in ms])
        self.max_depth = desc["max_depth"]
        self.ambient = Color3f(*desc["ambient"])
        self.background = Color3f(*desc["background"])

    def material(self, si, active):
        r = si.bsdf().eval_diffuse_reflectance(si, active).x
        return UInt32(dr.maximum(dr.floor(r * 256.0), 0.0))

    @dr.syntax
    def blocked(self, scene, o, d, dist, active):
        # Shadow rays pass through what does not block shadows (glass), as whitted's do.
        t0 = Float(0.0)
        blocked = Bool(False)
        go = Bool(active)
        while go:
            sr = Ray3f(o + t0 * d, d)
            sr.maxt = dist - t0
            si = scene.ray_intersect(sr, go)
            hit = go & si.is_valid()
            stops = hit & dr.gather(Bool, self.shadow, self.material(si, hit), hit)
            blocked |= stops
            go = hit & ~stops
            t0 = t0 + si.t + 1e-4
        return blocked

    @dr.syntax
    def sample(self, scene, sampler, ray_, medium=None, active=True):
        ray = Ray3f(ray_)
        L = Color3f(0.0)
        beta = Color3f(1.0)
        depth = UInt32(0)
        active = Bool(active)
        while active:
            si = scene.ray_intersect(ray, active)
            hit = active & si.is_valid()
            L[active & ~hit] += beta * self.background
            active = hit
            m = self.material(si, active)
            g = lambda arr: dr.gather(Float, arr, m, active)  # noqa: E731
            color = Color3f(g(self.color[0]), g(self.color[1]), g(self.color[2]))
            n = si.n
            front = dr.dot(n, ray.d) < 0
            n = dr.select(front, n, -n)
            p = si.p
            eps = 1e-4 * dr.maximum(1.0, dr.max(dr.abs(p)))
            origin = p + eps * n
            local = color * g(self.ka) * self.ambient
            for light in self.desc["lights"]:
                to = mi.Point3f(*light["position"]) - origin
                dist = dr.norm(to)
                lv = to / dist
                ndl = dr.dot(n, lv)
                lit = active & (ndl > 0)
                lit &= ~self.blocked(scene, origin, lv, dist, lit)
                r = 2.0 * ndl * n - lv
                spec = dr.select(g(self.n) == 0, 1.0, dr.power(dr.maximum(dr.dot(r, -ray.d), 0.0), g(self.n)))
                il = Color3f(*light["radiance"])
                local[lit] += color * g(self.kd) * ndl * il + g(self.ks) * spec * il
            L[active] += beta * local
            kind = dr.gather(UInt32, self.kind, m, active)
            active &= (depth < self.max_depth) & (kind != 0)
            d = ray.d
            refl = d - 2.0 * dr.dot(n, d) * n
            ior = g(self.ior)
            eta = dr.select(front, 1.0 / ior, ior)
            cos_i = dr.clip(-dr.dot(n, d), 0.0, 1.0)
            sin2_t = eta * eta * dr.maximum(1.0 - cos_i * cos_i, 0.0)
            through = (kind == 2) & (sin2_t < 1.0)
            cos_t = dr.sqrt(dr.maximum(1.0 - sin2_t, 0.0))
            refr = dr.normalize(eta * d + (eta * cos_i - cos_t) * n)
            dir_ = dr.select(through, refr, refl)
            start = dr.select(through, p - eps * n, p + eps * n)
            beta *= Color3f(g(self.tint[0]), g(self.tint[1]), g(self.tint[2]))
            ray = Ray3f(start, dir_)
            depth += 1
        return L, Bool(True), []


def main():
    root = sys.argv[1]
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    print(f"mitsuba {mi.__version__} {mi.variant()}, Whitted integrator, median of {runs} after a warm-up")
    for name in sorted(os.listdir(root)):
        folder = os.path.join(root, name)
        if not os.path.exists(os.path.join(folder, "scene.json")):
            continue
        desc, scene = load(folder)
        integrator = Whitted(mi.Properties(), desc)
        times = []
        for i in range(runs + 1):
            t = time.perf_counter()
            img = mi.render(scene, integrator=integrator, spp=desc["samples"])
            dr.eval(img)
            dr.sync_thread()
            if i > 0:
                times.append((time.perf_counter() - t) * 1e3)
        mi.util.write_bitmap(os.path.join(folder, "mitsuba.exr"), img)
        print(f"{name:<36} {statistics.median(times):9.1f} ms")


if __name__ == "__main__":
    main()
