# `make docs` builds this into out/site with warnings as errors (mkdocs build --strict).
# The pages of the guide include the README's sections (mkdocs-include-markdown-plugin):
# edit the README, not docs/*.md; the API pages are generated from the docstrings.
site_name: hinav
site_description: Hierarchical local planning (improved DWA) and curvature-adaptive MPC tracking for mobile robots
docs_dir: docs
theme:
  name: readthedocs
  navigation_depth: 3
markdown_extensions:
  - tables
  - fenced_code
  - toc:
      permalink: true
plugins:
  - search
  - include-markdown
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_submodules: true
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: false
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Architecture: index.md
  - Guide:
      - Quick start: quick-start.md
      - Install: install.md
      - The command line: the-command-line.md
      - Scenario files: scenario-files.md
      - Using hinav from Python: using-hinav-from-python.md
      - ROS 2: ros-2.md
      - Bags for Foxglove and ROS: bags-for-foxglove-and-ros.md
      - Live view in Foxglove: live-view-in-foxglove.md
      - nav2 parameters: nav2-parameters.md
      - Gymnasium: gymnasium.md
      - Animations: animations.md
      - Benchmarks: benchmarks.md
      - Tuning: tuning.md
      - "Maps: a map, a start and a goal": maps-a-map-a-start-and-a-goal.md
      - Safety layer and faults: safety-layer-and-faults.md
      - Cycle budget: cycle-budget.md
      - Where hinav reads the paper differently: where-hinav-reads-the-paper-differently.md
      - Development: development.md
      - Data: data.md
  - Measurements: measurements.md
  - API reference:
      - hinav (base layer): api/base.md
      - hinav.core: api/core.md
      - hinav.io: api/io.md
      - hinav.interfaces: api/interfaces.md
      - hinav.planning: api/planning.md
      - hinav.control: api/control.md
      - hinav.nav: api/nav.md
      - hinav.scenario: api/scenario.md
      - hinav.sim: api/sim.md
      - hinav.viz: api/viz.md
      - hinav.bench: api/bench.md
      - hinav.tune: api/tune.md
      - hinav.ros2: api/ros2.md
      - hinav.gym: api/gym.md
      - hinav.cli: api/cli.md
