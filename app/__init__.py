"""Control Lab web service: REST, websockets and batch jobs over the ``sims`` library."""

__version__ = "0.1.0"
