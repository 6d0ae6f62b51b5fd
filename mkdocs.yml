site_name: compliant
site_description: Design and verification of interaction controllers for robot manipulators
repo_url: ""
strict: true
docs_dir: docs
exclude_docs: |
  regenerate.py
site_dir: site
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            show_if_no_docstring: false
            filters: ["!^_"]
nav:
  - Getting started: index.md
  - Source documents and corrections: sources.md
  - Your own robot from a URDF: own_robot.md
  - Coming from MATLAB robstab/mussv: matlab.md
  - Methods:
      - Impedance control (Kazerooni): kazerooni.md
      - KUKA LWR 4+ model: kuka_lwr4.md
      - The bilateral two-port: twoport.md
      - Complementary stability: robust.md
      - Classical two-port tests: classical.md
      - Optimization studies: study.md
      - Running the schedule on a robot: controller.md
      - Time-domain simulation: simulate.md
  - API reference:
      - Overview: api/index.md
      - Impedance design: api/design.md
      - Robots: api/robots.md
      - Controllers: api/controllers.md
      - Two-port and indices: api/twoport.md
      - Robust stability: api/robust.md
      - Optimization studies: api/study.md
      - Simulation: api/simulate.md
      - Plots and reports: api/plots.md
      - Errors: api/errors.md
