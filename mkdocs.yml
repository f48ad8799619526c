site_name: Sit-to-stand muscle-potential explorer
site_description: Induced acceleration analysis of a 4-link sit-to-stand model (Schloemer & Siston), in milliseconds
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    primary: blue grey
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The explorer: explorer.md
  - Teaching: teaching.md
  - Lesson files: lessons.md
  - Trials and OpenCap sessions: trials.md
  - Models and the subject report: models.md
  - Muscle forces and contributions: contributions.md
  - Command line: cli.md
  - Python API: api.md
  - The science:
      - How it maps onto the paper: science.md
      - "Replication: Table 2, Figures 3-4": replication.md
      - The full 3D model: validation_3d.md
      - Video against motion capture: video_vs_mocap.md
      - What scaling changes: scaling.md
  - Performance: performance.md
  - Development: development.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_root_heading: true
            show_source: false
            docstring_style: google
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            heading_level: 4
