# earth_dam: a reservoir against a trapezoidal embankment of weak, porous Drucker-Prager soil
# (porosity 0.35, friction 30 degrees, cohesion 0.02) on a rough, impermeable foundation (the
# bottom wall: no_slip holds the soil, the water slides along it), in lab units (g = 1). The water
# seeps into the dry embankment (docs/theory/seepage.md, the pore-pressure model), a phreatic
# surface forms and falls towards the downstream toe, the downstream face wets and, where the
# seepage leaves it, the face sloughs along a shear band (colour by plastic_strain to see it): a
# Teton-like failure on first filling. Metrics (observer embankment): the seepage front's progress
# along the base (front_time.25 to breakthrough_time) and the downstream toe's displacement; the
# same embankment dry stands. pressure_scatter.water: the reservoir water's pressure noise over rho
# g H (H = 0.5, its depth), averaged over the second half of the run (issue 15). --phases soil
# --color-by saturation shows the embankment with its phreatic surface (the water drawn last would
# hide it). It starts at rest (initial.geostatic, issue 15): before t = 0 the embankment alone
# settles under gravity ramped from 0 over 0.5 with velocity damping 5 for 2 time units (the water
# held back), its velocities are then zeroed with its stresses kept, and the water arrives at t = 0.
# Without it the first second was the dry soil's drop under gravity switched on at once. The water
# is seeded 4 x 4 a cell (the soil 2 x 2): water that enters pores of porosity 0.35 spreads by 1/n,
# and at 2 x 2 it stood 0.7 particles a cell and direction there, too few to resolve its flow (the
# filter stone's finding, docs/seepage.md); the reservoir's pressure scatter with anti-locking on
# was then 0.18, at 4 x 4 it is below 0.1 (issue 15).
name: earth_dam
description: A reservoir seeps through a weak earth embankment; its downstream face wets and sloughs.
domain: {size: [3.0, 1.0], cells: [72, 24]}
time: {end: 14.0, dt: auto, cfl: 0.3, output_every: 0.1}
gravity: [0.0, -1.0]
numerics: {shape: linear, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 0.99}
boundaries: {left: slip, right: open, bottom: no_slip, top: open}
phases:
  - name: soil
    porosity: 0.35
    material: {model: elastoplastic, density: 2.65, bulk_modulus: 400.0, shear_modulus: 240.0,
               friction_angle: 30.0, cohesion: 0.02}
    bodies: [{shape: polygon, vertices: [[0.8, 0.0], [2.4, 0.0], [1.8, 0.6], [1.4, 0.6]]}]
  - name: water
    particles_per_cell: 4
    material: {model: fluid, density: 1.0, bulk_modulus: 400.0, viscosity: 0.0}
    bodies: [{shape: polygon, vertices: [[0.0, 0.0], [0.8, 0.0], [1.3, 0.5], [0.0, 0.5]]}]
interaction: {scheme: svf_node, hydraulic_conductivity: 0.3, porosity: 0.35}
initial: {geostatic: {phases: [soil], duration: 2.0, damping: 5.0, ramp: 0.5}}
metrics: {embankment: {phase: water, soil: soil}, pressure_scatter: {phase: water}}
render: {color_by: phase, size: [768, 256], fps: 20}
