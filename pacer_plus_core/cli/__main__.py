"""``python -m pacer_plus_core.cli``: the ``pacer-plus`` command."""

import sys

from pacer_plus_core.cli import main

sys.exit(main())
