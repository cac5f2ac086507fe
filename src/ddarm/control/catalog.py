"""The laws ddarm ships, by name: where each lives and what it is, read without importing it
(``ddarm list``, the registry). A law's module is imported when the law is first resolved
(:func:`ddarm.control.registry.resolve_law`); a test checks that each entry names its class
and gives that class's own ``description``."""

from __future__ import annotations

from importlib.metadata import entry_points

#: The entry-point group installed packages register their laws in.
ENTRY_POINT_GROUP = "ddarm.laws"

#: name -> ("module:Class", the law's one-line description)
SHIPPED_LAWS: dict[str, tuple[str, str]] = {
    "position": (
        "ddarm.control.position:PositionController",
        "Cartesian PD position control with gravity compensation",
    ),
    "position_dynamics": (
        "ddarm.control.position_dynamics:PositionDynamicsController",
        "resolved-acceleration position control with dynamics compensation (4.22)",
    ),
    "potential_field": (
        "ddarm.control.potential_field:PotentialFieldController",
        "artificial potentials: a well at the reference plus superquadric obstacles",
    ),
    "open_loop_force": (
        "ddarm.control.open_loop_force:OpenLoopForceController",
        "feedforward force on the force axes with active damping K_v; PD elsewhere",
    ),
    "proportional": (
        "ddarm.control.proportional:ProportionalForceController",
        "proportional explicit force control with feedforward (eq. 6.1)",
    ),
    "integral": (
        "ddarm.control.integral:IntegralForceController",
        "integral explicit force control (eq. 6.2)",
    ),
    "proportional_integral": (
        "ddarm.control.proportional_integral:ProportionalIntegralForceController",
        "proportional-integral explicit force control (eq. 3.3)",
    ),
    "pd": (
        "ddarm.control.pd:PDForceController",
        "PD explicit force control, the derivative by differencing (eq. 3.4)",
    ),
    "pd_filtered": (
        "ddarm.control.pd_filtered:PDFilteredForceController",
        "PD explicit force control with a first-order feedback filter (eq. 6.3)",
    ),
    "low_pass": (
        "ddarm.control.low_pass:LowPassForceController",
        "second-order low-pass explicit force control K/(s(s+a)) (eq. 6.4)",
    ),
    "impedance": (
        "ddarm.control.impedance:ImpedanceController",
        "second-order impedance control without dynamics compensation (eq. 6.5)",
    ),
    "impedance_dynamics": (
        "ddarm.control.impedance_dynamics:ImpedanceDynamicsController",
        "impedance control with dynamics compensation (eq. 6.7)",
    ),
    "impedance_acceleration": (
        "ddarm.control.impedance_acceleration:AccelerationImpedanceController",
        "impedance control with acceleration feedback instead of force feedback (§8.3)",
    ),
    "accommodation": (
        "ddarm.control.accommodation:AccommodationController",
        "accommodation control: PI on a force-yielding velocity (eqs. 4.60-4.69)",
    ),
    "stiffness": (
        "ddarm.control.stiffness:StiffnessController",
        "stiffness control: K_x held by a lead-lag + integral force loop (eq. 4.76)",
    ),
    "supervisor": (
        "ddarm.control.supervisor:Supervisor",
        "hybrid supervisor: position, impact, blend, force (§6.7.3, Fig. 6.13)",
    ),
    "adaptive_integral": (
        "ddarm.control.adaptive:AdaptiveIntegralController",
        "integral force control, K_fi scheduled on the environment identified online",
    ),
    "surface_following": (
        "ddarm.control.surface:SurfaceFollowingController",
        "explicit force control along an estimated surface normal, sliding along it, with "
        "friction compensation (§8.3)",
    ),
    "insertion": (
        "ddarm.control.insertion:InsertionController",
        "peg-in-hole: guarded approach, integral force along the hole's axis, lateral "
        "compliance, spiral search, jamming and wedging told by Whitney's conditions",
    ),
}


def listed_laws() -> dict[str, tuple[str, str]]:
    """Every law that has a name, as ``ddarm list`` shows it: (where it comes from, its
    description). The shipped ones are read off :data:`SHIPPED_LAWS`; a package's (entry
    point ``ddarm.laws``) is loaded for its description."""
    out = {name: ("packaged", desc) for name, (_, desc) in SHIPPED_LAWS.items()}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in out:
            continue
        try:
            desc = str(getattr(ep.load(), "description", ""))
        except Exception as exc:
            desc = f"(invalid: {type(exc).__name__}: {exc})"
        out[ep.name] = (f"entry point {ep.value}", desc)
    return out
