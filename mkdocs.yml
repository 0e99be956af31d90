# The reference as a site: `pip install -e '.[docs]' && mkdocs build --strict` (into site/,
# git-ignored; `.ci/run` builds it, and a dead link or anchor fails the build).
site_name: MPM sandbox
site_description: An interactive teaching sandbox for multiphase Material Point Method simulation
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.superfences
validation:
  # every kind of dead reference is a warning, so that strict mode fails on it
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Guide:
      - Running scenes and the scenario file: scenarios.md
      - "Drag between phases: the schemes": schemes.md
      - Seepage: seepage-guide.md
      - Pressure metrics: pressure-metrics.md
      - Anti-locking: anti-locking.md
      - Rendering, snapshots and comparing: rendering.md
      - Showcase scenes: showcase.md
      - "The window: sandbox play": window.md
      - Lessons: lessons-guide.md
      - "Performance: sandbox bench": bench-guide.md
      - Measured results: verification-guide.md
      - Tests: testing.md
      - "Jupyter: lessons as notebooks, the live view": jupyter.md
      - "Write your own drag scheme": write-a-scheme.md
  - Theory:
      - The theory: theory/index.md
      - "Two-phase MPM: a body per phase": theory/two-phase-mpm.md
      - Volume fractions and drag: theory/fractions-and-drag.md
      - "Seepage: the pore pressure and Darcy": theory/seepage.md
      - Volumetric locking and its cures: theory/anti-locking.md
      - The analytic references: theory/references.md
  - Reference:
      - "The command line: every command": cli.md
  - Measured:
      - Verification figures: verification.md
      - Bench figures: bench.md
      - What each lesson measured: lessons.md
  - Engine:
      - The model as implemented: engine/model.md
      - Seepage, term by term: engine/seepage.md
