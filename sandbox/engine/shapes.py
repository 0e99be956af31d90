"""Shape functions on the background grid (docs/theory/two-phase-mpm.md#shape-functions), as Taichi
functions.

Each returns, for one particle, the base node and per-axis weights and derivatives for the
`support(shape)` nodes along each axis; the 2-D weight is the tensor product.
- linear: the classic hat; 2 nodes per axis (shows cell-crossing noise).
- gimp:   uniform GIMP, particle half-width lp = h / (2 ppc); 3 nodes per axis (lp <= h/2).
- quadratic: quadratic B-spline; 3 nodes per axis.
"""

from __future__ import annotations

import taichi as ti

from sandbox.engine.grid import reach, support  # noqa: F401 (their home is grid.py)


def make_stencil(shape: str, fp, inv_h: float, lp_over_h: float):
    """A ti.func x -> (base: ivec2, w: (n x 2), dw: (n x 2)); derivatives are d/dx (1/length)."""
    n = support(shape)
    offset = 0.0 if shape == "linear" else 0.5

    @ti.func
    def stencil(xp):
        g = xp * inv_h
        base = ti.cast(ti.floor(g - offset), ti.i32)
        f = g - ti.cast(base, fp)  # position in cell units, relative to the base node
        w = ti.Matrix.zero(fp, n, 2)
        dw = ti.Matrix.zero(fp, n, 2)
        for d in ti.static(range(2)):
            if ti.static(shape == "linear"):
                w[0, d] = 1.0 - f[d]
                w[1, d] = f[d]
                dw[0, d] = -inv_h
                dw[1, d] = inv_h
            elif ti.static(shape == "quadratic"):
                w[0, d] = 0.5 * (1.5 - f[d]) ** 2
                w[1, d] = 0.75 - (f[d] - 1.0) ** 2
                w[2, d] = 0.5 * (f[d] - 0.5) ** 2
                dw[0, d] = -(1.5 - f[d]) * inv_h
                dw[1, d] = -2.0 * (f[d] - 1.0) * inv_h
                dw[2, d] = (f[d] - 0.5) * inv_h
            else:  # uGIMP, distances in cell units: r = particle - node
                lp = lp_over_h
                for k in ti.static(range(3)):
                    r = f[d] - k
                    a = ti.abs(r)
                    s = 1.0 if r >= 0 else -1.0
                    wk = 0.0
                    dk = 0.0
                    if a < lp:
                        wk = 1.0 - (r * r + lp * lp) / (2.0 * lp)
                        dk = -r / lp
                    elif a < 1.0 - lp:
                        wk = 1.0 - a
                        dk = -s
                    elif a < 1.0 + lp:
                        wk = (1.0 + lp - a) ** 2 / (4.0 * lp)
                        dk = -s * (1.0 + lp - a) / (2.0 * lp)
                    w[k, d] = wk
                    dw[k, d] = dk * inv_h
        return base, w, dw

    return stencil
