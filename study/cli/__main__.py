"""``python -m study.cli``: the same as the ``saa`` command."""

import sys

from study.cli import main

sys.exit(main())
