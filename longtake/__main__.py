"""``python -m longtake``: the same as the ``longtake`` command."""
import sys

from .cli import main

sys.exit(main())
