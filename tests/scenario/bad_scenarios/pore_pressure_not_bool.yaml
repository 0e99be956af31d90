# Mistake: interaction.pore_pressure given as a word other than true or false.
name: bad_example
domain: {size: [1.0, 1.0], cells: [10, 10]}
time: {end: 0.5}
phases:
  - name: water
    material: {model: fluid, density: 1.0, bulk_modulus: 100.0}
    bodies:
      - {shape: box, min: [0.0, 0.0], max: [1.0, 0.5]}
interaction: {pore_pressure: sometimes}
