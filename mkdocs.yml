site_name: pyrobocop
site_description: Optimal control, estimation and planning for robotic DAE systems with contact and obstacles
docs_dir: docs
site_dir: site
theme:
  name: readthedocs
strict: true
exclude_docs: |
  make_figures.py
  make_numbers.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Command line: cli.md
  - Defaults, and why: defaults.md
  - Complementarity choices: complementarity.md
  - Switch detection (FESD): fesd.md
  - Compile once, MPC: mpc.md
  - Plotting your own problem: plotting.md
  - Estimation and studies: studies.md
  - Why infeasible (diagnosis): diagnose.md
  - Better local optima (multi-start): multistart.md
  - Starting guesses: guesses.md
  - Robots (URDF, MuJoCo, 3-D replay): robots.md
  - Reference:
      - Public API: reference/api.md
      - Problem protocol: reference/protocol.md
      - Optional methods: reference/optional-methods.md
      - solve and its result: reference/solving.md
      - NLP layout: reference/nlp-layout.md
      - Collision avoidance: reference/collision.md
      - The original's quirks: reference/original-quirks.md
      - Published baselines: reference/baselines.md
  - Examples:
      - Gallery: examples/index.md
      - Planar pushing: examples/pushing.md
      - Pushing with obstacles: examples/pushing-obstacles.md
      - Mode sequences: examples/mode-sequence.md
      - Cart-pole with soft walls (estimation): examples/estimation.md
      - Belt drive unit: examples/bdu.md
      - Core swing-ups: examples/core.md
      - Small contact problems: examples/lcs.md
      - Car with obstacles: examples/car.md
      - Learned model (GP): examples/learned.md
      - Brachistochrone: examples/brachistochrone.md
      - Goddard rocket: examples/goddard.md
      - Cart-pole of dymos: examples/cartpole-dymos.md
      - Switching system: examples/switching.md
      - Damped pendulum (estimation): examples/pendulum-estimation.md
      - Arms from URDF: examples/arm.md
