"""``python -m service``: the same as ``pantomime serve``."""

import sys

from .cli import main

raise SystemExit(main(["serve", *sys.argv[1:]]))
