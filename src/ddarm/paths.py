"""Where the project's data files live: models, controllers and scenarios."""

from __future__ import annotations

from pathlib import Path


def project_root() -> Path:
    """The folder holding ``models/``, ``controllers/`` and ``scenarios/``.

    An editable install or a source checkout finds them two levels above the package; the
    ``DDARM_ROOT`` environment variable overrides that.
    """
    import os

    env = os.environ.get("DDARM_ROOT")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2]


MODELS_DIR = project_root() / "models"
ENVIRONMENTS_DIR = MODELS_DIR / "environments"
CONTROLLERS_DIR = project_root() / "controllers"
SCENARIOS_DIR = project_root() / "scenarios"
