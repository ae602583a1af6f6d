"""Alembic migrations of the accounts/exercise tables (``alembic upgrade head``)."""
