site_name: repro — one-shot path planning with an FCN
site_description: Kulvicius et al.'s one-shot path planner, reproduced, shipped and run on a robot
docs_dir: docs
exclude_docs: |
  hooks.py
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Plan on your own map: own-maps.md
  - On a ROS 2 robot: robot.md
  - Python API: api.md
  - CLI reference: cli.md
  - How it works: how-it-works.md
  - Beyond the paper: beyond.md
  - Deploy: deploy.md
  - Benchmarks: benchmarks.md
  - Reproduction: reproduction.md
  - For contributors: contributing.md
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            heading_level: 2
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
