"""Facts of the swimmer model that `swimbench model` reports."""

from __future__ import annotations

from .body import DOFS, JOINTS, SEGMENTS, TOTAL_MASS_KG, BodyModel, body_volume_l
from .errors import SwimbenchError
from .fluid import SEA_WATER_KG_M3


def model_facts(fluid_density: float = SEA_WATER_KG_M3, torso_boost_l: float = 3.0) -> dict:
    """Counts, mass, volume and full-submersion buoyancy of the swimmer."""
    if not 0.0 <= torso_boost_l <= 3.0:
        raise SwimbenchError(f"torso boost must be between 0 and 3 L, got {torso_boost_l}")
    model = BodyModel.build().model
    volume = body_volume_l()
    buoyant = body_volume_l(torso_boost_l)
    return {
        "segments": len(SEGMENTS),
        "joints": len(JOINTS),
        "dof": int(model.nv),
        "rotational_dof_named": len(DOFS),
        "mass_kg": round(TOTAL_MASS_KG, 4),
        "volume_l": round(volume, 3),
        "density_g_per_ml": round(TOTAL_MASS_KG / volume, 4),
        "torso_boost_l": torso_boost_l,
        "buoyant_volume_l": round(buoyant, 3),
        "fluid_density_kg_m3": fluid_density,
        "buoyancy_kg": round(buoyant * fluid_density / 1000.0, 3),
    }
