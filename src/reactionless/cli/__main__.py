"""``python -m reactionless.cli``."""

import sys

from reactionless.cli import main

sys.exit(main())
