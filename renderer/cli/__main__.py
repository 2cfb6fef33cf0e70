"""``python -m curvepatch.renderer.cli``: the same as the ``curvepatch`` command."""

import sys

from curvepatch.renderer.cli.main import main

sys.exit(main())
