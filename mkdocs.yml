# `make docs` builds this site (mkdocs build --strict: a broken link or reference fails) into site/.
site_name: vhwalkgen
site_description: Variable-height walking pattern generation for humanoid robots
docs_dir: docs
site_dir: site
strict: true
theme:
  name: mkdocs
  navigation_depth: 3
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Guide:
      - Architecture: architecture.md
      - Method: method.md
      - Problem files: problem-format.md
      - Scenarios and run folders: scenarios.md
      - Real robots: robot.md
      - Walking in physics: physics.md
      - Results: results.md
      - Push recovery: push-recovery.md
      - Viewing: viewing.md
      - Benchmarks: benchmarks.md
      - Reliability: reliability.md
  - API reference:
      - Overview: api/index.md
      - Generator: api/generator.md
      - Horizon (mpc): api/mpc.md
      - SQP: api/sqp.md
      - QP backends: api/qp.md
      - Terrains: api/terrain.md
      - Footsteps: api/footsteps.md
      - Model: api/model.md
      - Closed loop (sim): api/sim.md
      - Robots and the whole body: api/robot.md
      - Physics (MuJoCo): api/physics.md
      - Problem files (io): api/io.md
      - Scenarios and run folders: api/scenario.md
      - Figures and tables: api/viz.md
      - Errors: api/errors.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_submodules: false
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            filters: ["!^_"]
            heading_level: 2
markdown_extensions:
  - toc:
      permalink: true
  - admonition
