"""``python -m mrac_lesson``: see :mod:`mrac_lesson.cli`."""

import sys

from .cli import main

sys.exit(main())
