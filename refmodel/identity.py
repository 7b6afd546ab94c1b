"""Who the reference model is: its version, and the name it goes by among the engines a
case runs in (``attrition accuracy --engine reference``, ``engine`` in sweep.json)."""

__version__ = "0.1.0"
#: the reference model's name as an engine
REFERENCE = "reference"
