"""``python -m tactic_data.skin``: run the 4-board skin emulator, sending to HOST:PORT (see --help)."""

import sys

from tactic_data.skin.emulator import main

sys.exit(main())
