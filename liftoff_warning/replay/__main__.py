"""``python -m liftoff_warning.replay`` = ``liftoff-replay``."""

import sys

from .cli import main

sys.exit(main())
