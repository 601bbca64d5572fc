"""``python -m floatdamp.harness.cli``: the ``floatdamp`` command."""
import sys

from . import main

sys.exit(main())
