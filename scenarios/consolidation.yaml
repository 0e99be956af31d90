# consolidation: Terzaghi's 1-D consolidation (physics.md section 8). A saturated elastic soil
# column (porosity 0.4, E_oed = K + 4 G / 3 = 100) between slip walls on an impermeable floor is
# loaded on top by a surcharge p0 = 1, ramped over about one undrained wave period (a step rings
# at about +-0.6 p0). The pore water carries the load at first and drains through the top only;
# the pressure profile follows the series solution with c_v = (k / gamma_w) / (1 / E_oed + n / K_w),
# here k / gamma_w = 0.01 through the SVF drag coefficient mu = n / ((1 - n) (k / gamma_w)).
# No gravity: the pore pressure is the excess pressure.
name: consolidation
description: Terzaghi's consolidation - a loaded saturated soil column drains through its top.
domain: {size: [0.125, 1.25], cells: [4, 40]}
time: {end: 0.6, dt: auto, cfl: 0.3, output_every: 0.005}
gravity: [0.0, 0.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: open}
phases:
  - name: soil
    porosity: 0.4
    material: {model: elastic, density: 2.0, bulk_modulus: 60.0, shear_modulus: 30.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.125, 1.0]}]
    surcharge: {pressure: 1.0, ramp: 0.032}
  - name: water
    material: {model: fluid, density: 1.0, bulk_modulus: 1.0e4, viscosity: 0.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.125, 1.0]}]
interaction: {scheme: svf_node, drag: 66.6666667, volume_constraint: false}
metrics: {consolidation: {phase: water, soil: soil}}
render: {color_by: pressure, size: [128, 1280], fps: 30}
