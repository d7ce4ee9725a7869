"""Hostile inputs for the front ends (``python -m sph``, ``python -m compare``, ``python -m foam_cases``).

``generate.py`` builds the cases (deterministic for a seed): structure-aware scene mutations derived from
the real scenes ``sph/scenes/*.toml`` and the schema (``sph.scene.schema()``, from sph/scene_keys.toml and sph/weir_keys.toml), byte-level mutations of the
scene files, and argument lists for the three CLIs. ``runner.py`` runs each case the way the CLI runs
(its ``main(argv)``) in a forked child with a timeout and an address-space cap, and classifies the outcome.
"""
