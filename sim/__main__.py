"""``python -m sim``: the same as ``pantomime sim``."""

from .cli import main

raise SystemExit(main())
