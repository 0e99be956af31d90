# vibrating_bar: the first mode of a bar fixed at x = 0
# (docs/theory/references.md#the-vibrating-bar): L = 25, E = 100, rho = 1, v(x, 0) = v0 sin(beta x),
# beta = pi / (2 L), omega = beta sqrt(E / rho). Poisson's ratio 0 (K = E/3, G = E/2). The bar's top
# is free, so the metric's reference takes the plane-strain axial modulus E / (1 - nu^2) (= E here);
# at nu = 0.3 (K = 83.333, G = 38.462) the run matches it (frequency_error 1.3e-3). Not on --set
# domain.cells=[26,1]: there the bar is half a cell thick and the top wall's nodes hold it
# laterally, and it rings at sqrt(K + 4G/3) (0.106). Grid refinement: --set domain.cells=[104,4]
# (finer) or [26,1] (coarser). GIMP converges here (measured: frequency_error 7.1e-4, 2.1e-4, 5.9e-5
# at h = 1, 0.5, 0.25); linear hats do not, since particles cross cells (try --set
# numerics.shape=linear on the finer grid).
name: vibrating_bar
description: An elastic bar fixed at one end vibrates in its first mode; frequency against theory.
domain: {size: [26.0, 1.0], cells: [52, 2]}
time: {end: 30.0, dt: auto, cfl: 0.3, output_every: 0.05}
gravity: [0.0, 0.0]
numerics: {shape: gimp, particles_per_cell: 2, update: musl, transfer: flip, flip_ratio: 1.0}
boundaries: {left: no_slip, right: open, bottom: slip, top: slip}
phases:
  - name: bar
    material: {model: elastic, density: 1.0, bulk_modulus: 33.333333333333336, shear_modulus: 50.0}
    bodies: [{shape: box, min: [0.0, 0.0], max: [25.0, 0.5], velocity: ["0.1 * sin(pi * x / 50.0)", 0.0]}]
metrics: {vibrating_bar: {phase: bar}}
render: {color_by: speed, size: [1024, 64], fps: 30}
