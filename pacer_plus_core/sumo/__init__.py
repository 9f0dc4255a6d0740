"""SUMO co-simulation through libsumo (``bridge``) and grid-town scenarios from the pip tools (``town``)."""
