site_name: ddarm
site_description: A MuJoCo laboratory for the force control of a direct-drive SCARA arm (Volpe 1990)
docs_dir: docs
site_dir: build/site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            show_source: false
            show_root_heading: true
            heading_level: 2
            docstring_style: google
            members_order: source

hooks:
  - docs/hooks.py

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.arithmatex:
      generic: true

extra_javascript:
  - javascripts/katex-init.js
  - javascripts/katex/katex.min.js
  - javascripts/katex/contrib/auto-render.min.js
extra_css:
  - javascripts/katex/katex.min.css
  - stylesheets/extra.css

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guide:
      - The command line: guide/command-line.md
      - The Python API: guide/python-api.md
      - Learning tasks (gymnasium): guide/gym.md
      - Scenarios and controllers: guide/scenarios.md
      - The model: guide/model.md
      - Outputs: guide/outputs.md
      - Exports for other tools: guide/export.md
      - The timeline viewer: guide/viewer.md
      - Sweeps and reproductions: guide/sweeps.md
      - Faults and robustness: guide/faults.md
      - Analysis: guide/analysis.md
      - What surface MuJoCo renders: guide/contact.md
      - Peg-in-hole: guide/assembly.md
      - Artificial potentials: guide/potentials.md
      - Speed: guide/speed.md
  - Tutorials:
      - Your own controller: tutorials/own-controller.md
      - Your own environment: tutorials/own-environment.md
      - Slide along a surface: tutorials/slide-along-a-surface.md
      - Your own sensor model: tutorials/own-sensor.md
      - A sweep on a cluster: tutorials/cluster-sweep.md
      - Reading a run in a notebook: tutorials/notebook.md
  - Theory:
      - The plant model: theory/plant.md
      - The force control laws: theory/laws.md
      - Impact: theory/impact.md
      - Artificial potentials: theory/potentials.md
      - Beyond the thesis: theory/beyond.md
      - Force control along a surface: theory/surfaces.md
      - "Insertion: Whitney's conditions": theory/assembly.md
  - Reproduction gallery: gallery.md
  - Reference:
      - Command line: reference/cli.md
      - Scenario schema: reference/schema.md
      - Python API: reference/api.md

exclude_docs: |
  hooks.py
