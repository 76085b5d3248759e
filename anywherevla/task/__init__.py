"""Language -> task graph."""
