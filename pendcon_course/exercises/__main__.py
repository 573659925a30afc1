"""``python -m pendcon_course.exercises build|check``."""
import sys

from .build import main

sys.exit(main())
