"""``python -m attrition``: the same as the ``attrition`` console script."""

from .cli import main

main()
