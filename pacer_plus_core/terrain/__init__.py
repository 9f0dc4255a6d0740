"""Terrain: seeded height grids, a vectorised height query, MuJoCo height fields."""

from pacer_plus_core.terrain.heightfield import Terrain, TerrainKind, hfield_arrays, make_terrain

__all__ = ["Terrain", "TerrainKind", "hfield_arrays", "make_terrain"]
