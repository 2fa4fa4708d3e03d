"""Moved to ``tabletop.bench.executors`` (the sweep pool); this path is kept for one release."""

from tabletop.shims import moved

moved(globals(), __name__, "tabletop.bench.executors")


def run_options(spec, rerun):
    """Old: the ``RunOptions`` of one run of a sweep; now ``RunSpec.options(rerun)``."""
    return spec.options(rerun)


def what_ran(spec):
    """Old: what a run would have had, for its failed record; now ``RunSettings.what_ran()``."""
    from tabletop.scenario import load_scene
    from tabletop.settings import resolve

    try:
        return resolve(load_scene(spec.scenario_path), spec.options("off")).what_ran()
    except Exception:  # noqa: BLE001 - as before: the record then keeps the condition's own values
        return {}
