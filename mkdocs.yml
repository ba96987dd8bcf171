# The documentation site: `.venv/bin/mkdocs serve` to read it, `mkdocs build --strict` in the tests.
site_name: sensorimotor-embedding
site_description: How much geometry does a policy know? Sensorimotor embedding as an RL benchmark suite.
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
extra_css:
  - stylesheets/api.css  # the API pages' long code lines wrap
  - stylesheets/leaderboard.css  # the Leaderboard page uses the window's width
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
  sphinx_roles.py
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]  # the folder of this file: docs/hooks.py anchors it (not the current folder)
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [build/docs-src]  # laid out by docs/hooks.py (griffe does not follow package-dir)
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            extensions:
              - docs/sphinx_roles.py:SphinxRoles:  # the docstrings' :func: etc. as links
                  packages: [smembed]
validation:
  omitted_files: info  # pages not (yet) in the nav are built and linkable
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorial: tutorial.md
  - Environments: environments.md
  - Measuring a policy: measuring.md
  - Measures: measures.md
  - Measuring your own env: adapting.md
  - rl-baselines3-zoo: zoo.md
  - Trajectory distances: distances.md
  - Scale (landmark MDS): scale.md
  - LSPI: lspi.md
  - Reproduction results: results.md
  - Benchmarks: benchmarks.md
  - The geometry suite: suite.md
  - Leaderboard: leaderboard.md
  - Your algorithm on the leaderboard: your-algorithm.md
  - Extending: extending.md
  - Development: development.md
  - API reference:
      - api/index.md
      - smembed.envs: api/envs.md
      - smembed.agents: api/agents.md
      - smembed.embedding: api/embedding.md
      - smembed.benchmarks: api/benchmarks.md
