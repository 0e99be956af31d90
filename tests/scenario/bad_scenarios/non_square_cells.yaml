# Mistake: cells that are not square (0.1 x 0.0833).
name: bad_example
domain: {size: [2.0, 1.0], cells: [20, 12]}
time: {end: 0.5}
phases:
  - name: water
    material: {model: fluid, density: 1000, bulk_modulus: 2.0e6}
    bodies:
      - {shape: box, min: [0.0, 0.0], max: [1.0, 0.5]}
