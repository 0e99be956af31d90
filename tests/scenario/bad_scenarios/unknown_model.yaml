# Mistake: a material model that does not exist.
name: bad_example
domain: {size: [2.0, 1.0], cells: [20, 10]}
time: {end: 0.5}
phases:
  - name: water
    material: {model: plastic, density: 1000, bulk_modulus: 2.0e6}
    bodies:
      - {shape: box, min: [0.0, 0.0], max: [1.0, 0.5]}
