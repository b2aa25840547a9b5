"""Sphinx configuration of the API reference (``python -m sphinx -W docs/reference OUT``)."""

project = "explicable"
author = "explicable developers"
extensions = ["sphinx.ext.autodoc"]
autodoc_typehints = "signature"
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False}
html_theme = "alabaster"
html_title = "explicable API reference"
exclude_patterns = ["_build"]
