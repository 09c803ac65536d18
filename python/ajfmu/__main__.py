"""`python -m ajfmu COMMAND ...`: the same as the `ajfmu` command (ajfmu/cli.py)."""

import sys

from ajfmu.cli import main

sys.exit(main())
