# Mistake: a polygon whose vertices lie on one line.
name: bad_example
domain: {size: [2.0, 1.0], cells: [20, 10]}
time: {end: 0.5}
phases:
  - name: water
    material: {model: fluid, density: 1000, bulk_modulus: 2.0e6}
    bodies:
      - {shape: polygon, vertices: [[0.1, 0.1], [0.5, 0.5], [0.9, 0.9]]}
