# consolidation: Terzaghi's 1-D consolidation (docs/theory/references.md#skemptons-b). A saturated
# elastic soil column (porosity 0.4, E_oed = K + 4 G / 3 = 100) between slip walls on an impermeable
# floor is loaded on top by a surcharge p0 = 1, ramped over about one undrained wave period (a step
# rings at about +-0.6 p0). The pore water carries the load at first and drains through the top
# only; the pressure profile follows the series solution with c_v = (k / gamma_w) / (1 / E_oed + n /
# K_w), here k / gamma_w = 0.002 through the SVF drag coefficient mu = n / ((1 - n) (k / gamma_w)),
# slow enough that the pore water's inertia (drag relaxation time rho_w (k / gamma_w) / n = 0.005)
# does not show: with k / gamma_w = 0.01 it did, and the drainage lagged the series by 30%. No
# gravity: the pore pressure is the excess pressure. Two choices this scene needs (measured, see
# docs/seepage-guide.md): GIMP shape functions, because with linear hats the skeleton's top rows
# cross a cell near T_v = 0.5 and the pore pressure jumps there (error 0.33 at T_v = 0.5 against
# 0.025 with p0 = 0.5, which settles less than a cell); and pore_pressure_smoothing, without which
# rows of water crossing cells scatter the pressure and the run goes unstable late.
name: consolidation
description: Terzaghi's consolidation - a loaded saturated soil column drains through its top.
domain: {size: [0.125, 1.25], cells: [4, 40]}
time: {end: 2.6, dt: auto, cfl: 0.3, output_every: 0.01}
gravity: [0.0, 0.0]
numerics: {shape: gimp, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: slip, bottom: slip, top: open}
phases:
  - name: soil
    porosity: 0.4
    material: {model: elastic, density: 2.0, bulk_modulus: 60.0, shear_modulus: 30.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.125, 1.0]}]
    surcharge: {pressure: 1.0, ramp: 0.063}
  - name: water
    material: {model: fluid, density: 1.0, bulk_modulus: 2500.0, viscosity: 0.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.125, 1.0]}]
interaction: {scheme: svf_node, drag: 333.333333, volume_constraint: false, pore_pressure_smoothing: true}
metrics: {consolidation: {phase: water, soil: soil}}
render: {color_by: pressure, size: [128, 1280], fps: 30}
