"""weirlab SPH: the scene front end (sph.scene, sph.weir) of the C core build/sph.

A scene (TOML, sph/scenes/*.toml) is validated against one schema table (sph/scene_keys.toml, read by
sph.scene; the weir's section, sph/weir_keys.toml, is added by sph.weir, imported here), resolved into
RUN/scene.json (the contract: sph/SCENE.md) and run by the core. ``python -m sph --help`` lists the commands.
"""
from . import weir as _weir  # noqa: F401 - registers the weir section of the scene schema
from .scene import SceneError, load, resolve, write_json

__all__ = ["SceneError", "load", "resolve", "write_json"]
