"""`python -m tapcolumn` is the `tapcolumn` command."""

import sys

from tapcolumn.cli import main

sys.exit(main())
