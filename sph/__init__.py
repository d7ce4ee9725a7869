"""weirlab SPH: the scene front end (sph.scene, sph.weir) of the C core build/sph.

A scene (TOML, sph/scenes/*.toml) is validated against one schema table (sph.scene.SCHEMA), resolved into
RUN/scene.json (the contract: sph/SCENE.md) and run by the core. ``python -m sph --help`` lists the commands.
"""
from .scene import SceneError, load, resolve, write_json

__all__ = ["SceneError", "load", "resolve", "write_json"]
