"""The simulation core: tiles, worlds and world sources, sensing, memory, moves, paths and seeds.

Nothing here knows a plug-in, an episode loop or a run: every layer above builds on it.
"""
