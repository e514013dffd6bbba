"""Comparisons of planners and controllers on the same scenarios (``spacebot plan-compare``)."""
