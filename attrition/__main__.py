"""``python -m attrition``: the same as the ``attrition`` console script."""

from attrition.cli import main

main()
