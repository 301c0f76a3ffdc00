"""The thesis's flight controllers (sections 4.4-4.7 and 5.5): pure numpy/scipy.

* :mod:`~baselines.control.attitude`: the coaxial inner loop, the ATEA observer-based controller of
  section 4.5 on the linearised model (4.35), discretised for 50 Hz;
* :mod:`~baselines.control.rpt`: the RPT outer-loop gains (4.58)-(4.63) and (5.9)-(5.13);
* :mod:`~baselines.control.outer`: the complete outer loops with the command generators (4.64), (5.14);
* :mod:`~baselines.control.reference`: local-wall references from laser ranges (4.65)-(4.69);
* :mod:`~baselines.control.stick`: the agents' stick controllers (the thesis's loops or simple PID/LQR);
* :mod:`~baselines.control.linear`: invariant zeros, subspaces, pole placement, ZOH.

See ``docs/controllers.md``.
"""

from baselines.control.attitude import (
    CHAIN_EIGENVALUES,
    CONTROL_DT,
    OBSERVER_EIGENVALUES,
    OBSERVER_EIGENVALUES_4_44,
    AttitudeDesign,
    AttitudeModel,
    CoaxialAttitudeController,
    DiscreteAttitudeGains,
    coaxial_attitude_model,
    design_attitude_controller,
    discretize_attitude_design,
    observer_based_closed_loop,
    steady_acceleration_gain,
)
from baselines.control.linear import invariant_zeros
from baselines.control.outer import (
    CoaxialCommandGenerator,
    CoaxialOuterController,
    QuadPositionController,
    QuadStickGains,
    quad_command_generator,
)
from baselines.control.reference import (
    FilteredDifference,
    OuterReference,
    corner_reference,
    fit_wall,
    rotation_body_from_wall,
    wall_following_reference,
)
from baselines.control.rpt import (
    COAXIAL_DESIGN,
    QUAD_XY_DESIGN,
    QUAD_Z_DESIGN,
    RptAxis,
    RptDesign,
    RptHeaveAxis,
    rpt_gains,
    rpt_heave_gains,
    rpt_integral_gains,
)

__all__ = [
    "CHAIN_EIGENVALUES",
    "COAXIAL_DESIGN",
    "CONTROL_DT",
    "OBSERVER_EIGENVALUES",
    "OBSERVER_EIGENVALUES_4_44",
    "QUAD_XY_DESIGN",
    "QUAD_Z_DESIGN",
    "AttitudeDesign",
    "AttitudeModel",
    "CoaxialAttitudeController",
    "CoaxialCommandGenerator",
    "CoaxialOuterController",
    "DiscreteAttitudeGains",
    "FilteredDifference",
    "OuterReference",
    "QuadPositionController",
    "QuadStickGains",
    "RptAxis",
    "RptDesign",
    "RptHeaveAxis",
    "coaxial_attitude_model",
    "corner_reference",
    "design_attitude_controller",
    "discretize_attitude_design",
    "fit_wall",
    "invariant_zeros",
    "observer_based_closed_loop",
    "quad_command_generator",
    "rotation_body_from_wall",
    "rpt_gains",
    "rpt_heave_gains",
    "rpt_integral_gains",
    "steady_acceleration_gain",
    "wall_following_reference",
]
