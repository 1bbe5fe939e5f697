"""The lesson's loop in its other environments: plain numpy, a python-control block diagram, sympy, and
the cross-check of all of them (``09_five_environments``)."""
