# Mistake: an elastoplastic material with no friction and no cohesion.
name: bad_example
domain: {size: [2.0, 1.0], cells: [20, 10]}
time: {end: 0.5}
phases:
  - name: water
    material: {model: elastoplastic, density: 2000, bulk_modulus: 1.0e7, shear_modulus: 5.0e6}
    bodies:
      - {shape: box, min: [0.0, 0.0], max: [1.0, 0.5]}
