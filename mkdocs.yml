site_name: Chamfer
site_description: Force-guided robotic assembly programmed as hybrid automata
docs_dir: docs
site_dir: site
strict: true
# Every page in docs/ is in the nav (tests/test_docs.py checks it).
nav:
  - Home: index.md
  - Getting started:
      - First steps: getting-started.md
      - Watching a run: watching.md
      - Your own repository: your-repository.md
  - Task language guide: task-language.md
  - Reference:
      - Task files: reference/task-files.md
      - Skills: reference/skills.md
      - Detectors: reference/detectors.md
      - Signals: reference/signals.md
      - Controllers: reference/controllers.md
      - Units: reference/units.md
      - Fixtures: reference/fixtures.md
      - Robot values: reference/robot-values.md
      - Statecharts: reference/statecharts.md
      - Python API: reference/api.md
      - The control laws: controllers.md
      - Cited texts: references.md
  - Assemblies:
      - Peg in hole: assemblies/peg-in-hole.md
      - Multi-tier: assemblies/multi-tier.md
      - Sun gear: assemblies/sun-gear.md
      - Keyed maze: assemblies/keyed-maze.md
      - Forward clutch: assemblies/forward-clutch.md
  - Robots:
      - One task file, two robots: robots.md
      - AdeptOne: adeptone.md
      - Kinova Gen3 Lite: kinova.md
      - The simulation: simulation.md
  - Parts: parts.md
  - Search: choosing-a-search.md
  - Tuning and scale: tuning.md
  - Results:
      - The thesis assemblies: results.md
      - Both robots: results-robots.md
  - Testing: testing.md
  - Performance: performance.md
  - Architecture: architecture.md
  - Extending: extending.md
  - Changelog: changelog.md
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
