# The docs site: `make docs` (or `mkdocs build --strict`) builds it into site/; tests/test_docs.py
# builds it in the default test run, so a broken link or a missing page fails.
site_name: crossformer-bench
site_description: The CrossFormer (CoRL 2024) real-robot evaluation, rebuilt as Gymnasium MuJoCo envs.
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
  palette:
    primary: indigo

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Packaging and installing: PACKAGING.md
  - Environments:
      - environments/index.md
      - WidowX: environments/widowx.md
      - Franka: environments/franka.md
      - ALOHA: environments/aloha.md
      - LoCoBot: environments/locobot.md
      - Go1: environments/go1.md
      - Tello: environments/tello.md
      - Data-only stand-ins: environments/stand-ins.md
  - Protocols and metrics: protocols.md
  - Planning trials: PLANNING.md
  - Evaluating your own policy: OWN_POLICY.md
  - Leaderboard: leaderboard.md
  - Datasets and the mixture: DATASETS.md
  - LeRobot and RLDS formats: FORMATS.md
  - Training and checkpoints:
      - training/index.md
      - CrossFormer: training/crossformer.md
      - Single-robot and Octo-like: training/single-robot.md
      - ACT: training/act.md
      - ViNT-like: training/vint.md
      - Aligned actions (Yang et al.): training/aligned.md
      - Proprio MLP: training/mlp.md
      - Go1 RL experts: training/go1-experts.md
      - Conv BC and the learners: LEARNERS.md
  - Results:
      - results/index.md
      - The shipped CrossFormer: results/crossformer.md
      - The baselines: results/baselines.md
      - Headroom: results/headroom.md
      - Latency in the loop: results/latency.md
  - Performance: performance.md
  - Ray: RAY.md
  - Reproducibility: REPRODUCIBILITY.md
  - Architecture: DESIGN.md
  - Contributing: contributing.md
  - Changelog: changelog.md

# The generators and the examples are not pages.
exclude_docs: |
  scripts/

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

# Pictures that live beside their data (the report's figures, the checkpoints' learning
# curves) join the site without a copy in docs/.
hooks:
  - docs/scripts/mkdocs_hooks.py

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  # `--8<-- "FILE"` includes a file of the repository (CONTRIBUTING.md, leaderboard/SCHEMA.md,
  # the report), so a page shows it without a copy; a missing file fails the build.
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          # envs/ imports as crossformer_bench.envs; read statically, it is the top-level `envs`.
          paths: ["."]
          options:
            members: false
            show_root_heading: true
            show_root_full_path: false
            show_bases: false
            show_source: false
            heading_level: 3
            docstring_style: null
