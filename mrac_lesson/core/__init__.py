"""The loop's core: settings, validation, plants and design, the one right-hand side, simulation and results.

Nothing is imported here; import the modules themselves (``mrac_lesson.core.simulation``), or the public
names from :mod:`mrac_lesson`.
"""
