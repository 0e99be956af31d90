# Mistake: a source that stops before it starts.
name: bad_example
domain: {size: [1.0, 1.0], cells: [10, 10]}
time: {end: 0.5}
phases:
  - name: rain
    material: {model: fluid, density: 1.0, bulk_modulus: 100.0}
    emit: {every: 0.1, start: 0.4, end: 0.2}
    bodies:
      - {shape: box, min: [0.0, 0.9], max: [1.0, 0.95]}
