# Mistake: a circle given a box's key (max).
name: bad_example
domain: {size: [2.0, 1.0], cells: [20, 10]}
time: {end: 0.5}
phases:
  - name: water
    material: {model: fluid, density: 1000, bulk_modulus: 2.0e6}
    bodies:
      - {shape: circle, center: [1.0, 0.5], radius: 0.2, max: [1.0, 0.5]}
