"""One module per CLI sub-command; see :mod:`prism_plan.cli`."""
