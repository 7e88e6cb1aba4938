"""``python -m hinav.cli``."""

from hinav.cli import main

main()
