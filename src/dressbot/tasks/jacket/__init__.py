"""Personalised jacket dressing (seed 003): Table II protocol, Table I plan, end-to-end trials on Baxter.

Notation: joints J^m of the eight upper-body parts (robot frame [m]); the right hand's movement model
``p(J^m) = sum_k pi_k N(mu_k, Sigma_k)``; eq. (3) ``d_k = |p_rh - mu_k|``; eq. (4)
``l = argmin_k pi_k d_k s.t. pi_k >= 1/K``.
"""

#: the robot backends of every jacket command that moves a robot (``--robot``): the MuJoCo Baxter and the
#: kinematic ablation (:mod:`dressbot.tasks.jacket.scene`)
ROBOT_BACKENDS: tuple[str, ...] = ("sim", "kinematic")

__all__ = ["ROBOT_BACKENDS"]
