# Mistake: a surcharge with a negative pressure (a pull, not a load).
name: bad_example
domain: {size: [1.0, 1.0], cells: [10, 10]}
time: {end: 0.5}
phases:
  - name: soil
    porosity: 0.4
    surcharge: {pressure: -1.0}
    material: {model: elastic, density: 2.0, bulk_modulus: 60.0, shear_modulus: 30.0}
    bodies:
      - {shape: box, min: [0.0, 0.0], max: [1.0, 0.5]}
