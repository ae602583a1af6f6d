"""Controllers: one compiled step per lecture method, built from a design."""
