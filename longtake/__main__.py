"""``python -m longtake``: the same as the ``longtake`` command."""
import sys

from .entry import main

sys.exit(main())
