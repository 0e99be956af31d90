"""stencil.py and shapes.py: the shape functions' partition of unity, gradients and linear
reproduction, on every shape."""

import numpy as np
import pytest
import taichi as ti

from sandbox.engine import runtime
from sandbox.engine.shapes import make_stencil, support
from sandbox.model import SHAPES


@pytest.mark.parametrize("shape", SHAPES)
def test_shape_functions_partition_of_unity_and_gradients(shape):
    """sum N = 1, sum grad N = 0, sum N x_I = x (linear reproduction), grad N = dN/dx
    numerically."""
    runtime.ensure("cpu", "f64")
    h = 0.1
    stencil = make_stencil(shape, ti.f64, 1.0 / h, 0.25)
    n = support(shape)
    pts = np.random.default_rng(1).uniform(0.3, 0.7, size=(200, 2))
    xs = ti.Vector.field(2, ti.f64, shape=len(pts))
    out = ti.field(ti.f64, shape=(len(pts), 6))
    xs.from_numpy(pts)

    @ti.kernel
    def evaluate(eps: ti.f64):
        for p in xs:
            base, w, dw = stencil(xs[p])
            s = 0.0
            g = ti.Vector([0.0, 0.0])
            rep = ti.Vector([0.0, 0.0])
            fd = 0.0
            for a, b in ti.static(ti.ndrange(n, n)):
                N = w[a, 0] * w[b, 1]
                s += N
                g += ti.Vector([dw[a, 0] * w[b, 1], w[a, 0] * dw[b, 1]])
                rep += N * ti.cast(base + ti.Vector([a, b]), ti.f64) * h
            # central difference of the first node's 1-D weight along x against its derivative
            bp, wp, _ = stencil(xs[p] + ti.Vector([eps, 0.0]))
            bm, wm, _ = stencil(xs[p] - ti.Vector([eps, 0.0]))
            if bp[0] == base[0] and bm[0] == base[0]:
                fd = ti.abs((wp[1, 0] - wm[1, 0]) / (2 * eps) - dw[1, 0])
            out[p, 0] = s
            out[p, 1] = g.norm()
            out[p, 2] = (rep - xs[p]).norm()
            out[p, 3] = fd

    evaluate(1e-7)
    r = out.to_numpy()
    assert np.abs(r[:, 0] - 1).max() < 1e-12
    assert r[:, 1].max() < 1e-9
    assert r[:, 2].max() < 1e-12
    assert r[:, 3].max() < 1e-4 / h
