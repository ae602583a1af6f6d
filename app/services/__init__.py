"""Services: the logic behind the routers (simulation pools, validation, batch jobs)."""
