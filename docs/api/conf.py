"""Sphinx configuration of the API reference (``make docs``; issue 13 item 7).

autodoc reads the docstrings, numpydoc their ``Parameters`` / ``Returns`` sections; the pages
are the modules by pipeline stage (``index.rst``). Built with ``-W``: a warning fails it.
"""

project = "silo-flow testbed"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "numpydoc"]
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_validation_checks: set = set()  # parse the sections; style is ruff's business
html_theme = "alabaster"
exclude_patterns = ["_build"]
