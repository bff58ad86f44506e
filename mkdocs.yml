# The emran documentation site: `mkdocs serve` after `pip install -e ".[docs]"`.
# Built offline: no fonts, scripts or styles come from another host (tests/docs/test_docs.py checks it);
# equations are turned into MathML at build time (docs/hooks/equations.py), so no MathJax is loaded.
site_name: emran
site_description: Online-learning minimal resource allocating RBF networks and the neural
  discrete-time sliding mode control of robot arms that uses them
docs_dir: docs
exclude_docs: |
  hooks/
  # the committed run's Markdown report: the Results page renders the same from results.json
  results/results.md
  # the committed conditions studies' Markdown reports (their report.html are served as they are)
  results/conditions*/report.md
strict: true
watch:
  - src
# the source pages are generated (docs/hooks/source_pages.py) and reached from links, not the nav
not_in_nav: |
  /source/emran/

theme:
  name: material
  font: false
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
  palette:
    scheme: default
    primary: indigo

extra_css:
  - stylesheets/extra.css

extra:
  generator: false

hooks:
  - docs/hooks/source_pages.py
  - docs/hooks/api_pages.py
  - docs/hooks/extra_pages.py
  - docs/hooks/result_files.py
  - docs/hooks/equations.py
  - docs/hooks/notes.py
  - docs/hooks/sphinx_roles.py
  - docs/hooks/mathml.py
  - docs/hooks/timing.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - markdown-exec:
      # python only: the pyodide formatter would add a stylesheet importing from a CDN
      languages: [python]
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            docstring_options:
              # the project's docstrings often give a parameter's type in its prose
              warn_missing_types: false
            show_source: true
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            filters: ["!^_"]
            show_if_no_docstring: false

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The method: method.md
  - Tutorials:
      - Online learning on a stream: tutorials/online-learning.md
      - The NN-SMC on the 2-link arm: tutorials/nn-smc.md
      - Your own arm from a URDF: tutorials/urdf-arm.md
      - A Monte Carlo sweep on Dask: tutorials/sweep.md
      - Tuning with the equal budget: tutorials/tuning.md
      - The faults table: tutorials/faults.md
  - Results: results.md
  - API reference:
      # filled from the package at build time (docs/hooks/api_pages.py)
      - api/index.md
  - Design:
      - The house (DESIGN.md): DESIGN.md
      - Extending emran: extending.md
      - Paper notes (PAPER-NOTES.md): PAPER-NOTES.md
  - Source: source/index.md
