site_name: colloidem
site_description: CFD-DEM engine for colloidal fouling and backwashing of membranes
site_url: https://colloidem.github.io/colloidem/
repo_url: https://github.com/colloidem/colloidem
repo_name: colloidem/colloidem
edit_uri: edit/main/docs/
copyright: The colloidem developers, MIT OR Apache-2.0
docs_dir: docs

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: teal
      toggle:
        icon: material/brightness-4
        name: dark mode
    - scheme: slate
      primary: teal
      toggle:
        icon: material/brightness-7
        name: light mode

nav:
  - Home: index.md
  - Installation: install.md
  - Tutorial: tutorial.md
  - User guide:
      - Materials and interactions: guide/materials.md
      - Simulations: guide/simulation.md
      - Fluid and coupling: guide/fluid.md
      - Filtration and backwash: guide/toolkit.md
      - Analysis and events: guide/analysis.md
      - Long runs and resuming: guide/runs.md
      - Command line: guide/cli.md
      - Parameter sweeps: guide/sweeps.md
  - Studies:
      - Overview: studies/index.md
      - 1. Clogging topologies: studies/clogging_topologies.md
      - 2. Pore backwash: studies/pore_backwash.md
      - 3. Temperature: studies/temperature.md
      - 4. Soft cake: studies/soft_cake.md
      - Validation: validation.md
  - Physics reference: physics.md
  - Embedding from Rust: rust.md
  - Performance:
      - Performance: performance.md
      - Scaling beyond one node: scaling.md
  - API reference: api.md

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
