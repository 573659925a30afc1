"""``python -m pendcon_course COMMAND``: see :mod:`pendcon_course.cli`."""
import sys

from .cli import main

sys.exit(main())
