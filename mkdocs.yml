# The documentation site: `make docs` (warnings are errors) builds it into site/.
site_name: flagellum
site_description: A fast Rust simulator of flagellum-like swimming robots, with Gymnasium environments
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
# The repository's pages link to files outside docs/ (the Rust sources, the tests, the
# spec): those are links into the repository, not into the site.
validation:
  links:
    not_found: info
    absolute_links: info
    unrecognized_links: info
exclude_docs: |
  scripts/
  data/
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [py-wrappers]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
nav:
  - Quick start: index.md
  - Install: install.md
  - Environments:
      - Swim-v0: gen/envs/Swim-v0.md
      - PathFollowing-v1: gen/envs/PathFollowing-v1.md
      - VesselNavigation-v1: gen/envs/VesselNavigation-v1.md
      - Environments in depth: envs.md
      - Vector and batch API: batch.md
      - Rendering: render_path.md
  - Benchmark:
      - The RL-vs-LOS benchmark: benchmark.md
      - The planner bound: planner.md
      - Speed (throughput benchmarks): benchmarks.md
      - Agents and training: agents.md
  - How to add a suite, a policy, an action mode: howto.md
  - The full guide: guide.md
  - Model and engine:
      - Engine: engine.md
      - Architecture: architecture.md
      - Guidance (LOS): guidance.md
      - Joint control: joint_control.md
      - Vessel: vessel.md
      - Cardiovascular model: cardio.md
      - Thesis targets: thesis-targets.md
      - Reliability: reliability.md
  - API reference: api.md
  - Changelog: changelog.md
