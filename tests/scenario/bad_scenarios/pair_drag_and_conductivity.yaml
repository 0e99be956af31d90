# Mistake: a pair given both drag and hydraulic_conductivity (with porosity).
name: bad_example
domain: {size: [2.0, 1.0], cells: [20, 10]}
time: {end: 0.5}
phases:
  - name: water
    material: {model: fluid, density: 1000, bulk_modulus: 2.0e6}
    bodies:
      - {shape: box, min: [0.0, 0.0], max: [1.0, 0.5]}
  - name: stone
    fixed: true
    porosity: 0.4
    material: {model: elastic, density: 2600, bulk_modulus: 1.0e7, shear_modulus: 5.0e6}
    bodies:
      - {shape: box, min: [1.0, 0.0], max: [2.0, 0.5]}
interaction:
  pairs:
    - {phases: [water, stone], drag: 5, hydraulic_conductivity: 1.0e-3, porosity: 0.4}
