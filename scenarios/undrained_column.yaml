# undrained_column: Skempton's B in 1-D (docs/theory/seepage.md#skemptons-b and
# docs/theory/references.md#skemptons-b, docs/seepage.md, "A closed loaded top"). The consolidation
# scene's column (porosity 0.4, E_oed = K + 4 G / 3 = 100, K_w = 2500) with its top closed: the box
# ends at the soil's top and that side is a slip wall, the floor and the sides are walls too, so no
# water can leave. The surcharge p0 = 1, ramped over about one undrained wave period, is then shared
# between skeleton and pore water: with incompressible grains the water takes B p0, B = (K_w / n) /
# (K_w / n + E_oed) = 0.984, at once and for good (no drainage, no consolidation). Metric
# undrained_ratio: the mean pore pressure over the column after the ramp and two wave periods, over
# B p0 (1 is exact). Before the closed top's tie (the loading plate is impermeable: the water moves
# down with the skeleton under it) the wall held the water while the skeleton was pushed down
# beneath it, took the water's share n p, and the column settled at 1.60 p0 (p0 = sigma' + (1 - n) p
# predicts 1.62 p0). No pore_pressure_smoothing (consolidation needs it for rows of water that cross
# cells; here nothing moves): with it the ratio reads 1.013 and, from t = 0.6 on, the pressure of
# the closed column grows (doubling about every 0.1 s, unstable by t = 1.4; with or without the
# tie), while without it the ratio stays 1.0054 to t = 1.5 at least.
name: undrained_column
description: Skempton's B - a loaded saturated soil column with a closed top carries p0 in its pore water.
domain: {size: [0.125, 1.0], cells: [4, 32]}
time: {end: 0.4, dt: auto, cfl: 0.3, output_every: 0.01}
gravity: [0.0, 0.0]
numerics: {shape: gimp, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: slip}
phases:
  - name: soil
    porosity: 0.4
    material: {model: elastic, density: 2.0, bulk_modulus: 60.0, shear_modulus: 30.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.125, 1.0]}]
    surcharge: {pressure: 1.0, ramp: 0.063}
  - name: water
    material: {model: fluid, density: 1.0, bulk_modulus: 2500.0, viscosity: 0.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.125, 1.0]}]
interaction: {scheme: svf_node, drag: 333.333333, volume_constraint: false}
metrics: {undrained: {phase: water, soil: soil}}
render: {color_by: pressure, size: [128, 1024], fps: 30}
