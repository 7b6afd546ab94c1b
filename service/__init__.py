"""HTTP API over refmodel: ``create_app()`` in service/app.py; ``attrition serve``."""
