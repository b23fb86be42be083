# The documentation site: `mkdocs build --strict` (tests/test_docs.py builds it), `mkdocs serve` to read it.
site_name: phantom-cosim
site_description: The PHANToM haptic robot, its Cartesian PID controller and its planner as FMI FMUs in SSP
docs_dir: docs
strict: true
# figures/ holds the benchmarks' recorded output, included by speed.md; hooks.py writes the generated pages.
exclude_docs: |
  figures/
  hooks.py
hooks:
  - docs/hooks.py
extra_css:
  - stylesheets/extra.css
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [docs]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Using it:
      - Running the system: running.md
      - From Python: python.md
      - Sweeps and tuning: sweeps-and-tuning.md
      - Replacing a block: replacing-a-block.md
  - The FMUs:
      - The FMUs: fmus.md
      - Using them in other tools: other-tools.md
      - FMI 3.0 and Model Exchange: fmi3-and-model-exchange.md
  - The master:
      - What the master runs (SSP rules): ssp-rules.md
      - Other masters: other-masters.md
  - Speed: speed.md
  - Reference:
      - Python API: reference/api.md
      - Command line: reference/cli.md
      - FMU interfaces: reference/fmus.md
  - The model: phantom-model.md
  - Contributing: contributing.md
