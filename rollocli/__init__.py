"""rollo: plan, simulate, fly and analyse a hybrid rolling/flying quadrotor.

The package follows the layout in the README's design notes: one subpackage per domain concept,
``cli`` on top, and each heavy dependency confined to one package (pybullet to ``plant``,
pymavlink to ``link``, matplotlib to ``plotting``).
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
