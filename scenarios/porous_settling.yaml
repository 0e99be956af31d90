# porous_settling: water settles onto a fixed porous block under the naive model; the volume
# constraint keeps it from over-filling the pores (docs/theory/seepage.md#the-volume-constraint).
# --set interaction.volume_constraint=false and the block over-fills.
name: porous_settling
description: Water settles onto a fixed porous block; the volume constraint keeps it from over-filling.
domain: {size: [0.5, 1.0], cells: [16, 32]}
time: {end: 1.0, dt: auto, cfl: 0.3, output_every: 0.02}
gravity: [0.0, -9.81]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99, damping: 5.0}
boundaries: {left: slip, right: slip, bottom: no_slip, top: open}
phases:
  - name: stone
    fixed: true
    porosity: 0.4
    material: {model: elastic, density: 2650.0, bulk_modulus: 1.0e7, shear_modulus: 1.0e7}
    bodies: [{shape: box, min: [0.0, 0.0], max: [0.5, 0.3]}]
  - name: water
    material: {model: fluid, density: 1000.0, bulk_modulus: 1.0e6, viscosity: 0.001}
    bodies: [{shape: box, min: [0.0, 0.34], max: [0.5, 0.6]}]
interaction: {scheme: svf_node, drag: 1.0e4, volume_constraint: true, pore_pressure: false}
metrics: {saturation: {}}
render: {color_by: saturation, size: [256, 512], fps: 30}
