"""Profile and mission schemas, YAML loading and validation errors."""

from rollocli.config.loader import DEFAULT_PROFILE, bundled_dir, load_profile, resolve
from rollocli.config.mission import Mission, Mobility, load_mission
from rollocli.config.profile import AIR_DENSITY_KG_M3, GRAVITY_M_S2, Pid, Profile
from rollocli.config.schema import build

__all__ = [
    "AIR_DENSITY_KG_M3",
    "DEFAULT_PROFILE",
    "GRAVITY_M_S2",
    "Mission",
    "Mobility",
    "Pid",
    "Profile",
    "build",
    "bundled_dir",
    "load_mission",
    "load_profile",
    "resolve",
]
