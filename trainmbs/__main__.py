"""``python -m trainmbs``: the same as the ``trainmbs`` command."""
import sys

from trainmbs.cli import main

sys.exit(main())
