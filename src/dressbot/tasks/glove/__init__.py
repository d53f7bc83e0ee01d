"""Bi-manual glove dressing (seed 000): task tree, Algorithm 1, primitives, baselines, experiments.

Modules: :mod:`~dressbot.tasks.glove.decision` (tree T, ``conditions_check``, Algorithm 1),
:mod:`~dressbot.tasks.glove.primitives` (pulling, angle alignment, base-to-tip and their controllers),
:mod:`~dressbot.tasks.glove.trial` (ours, baselines 1 and 2), :mod:`~dressbot.tasks.glove.experiments`
(Table I, Fig. 4, Fig. 5), :mod:`~dressbot.tasks.glove.world` (the primitives' motions over the robot
protocol) built from :mod:`~dressbot.tasks.glove.backend` (MuJoCo Baxter or the kinematic robot, the
world's glove, the camera), :mod:`~dressbot.tasks.glove.perception`, :mod:`~dressbot.tasks.glove.oracle`
(counted ground truth), :mod:`~dressbot.tasks.glove.trial_log` and :mod:`~dressbot.tasks.glove.frames`,
:mod:`~dressbot.tasks.glove.cli` (``dressbot glove run|bench``) and
:mod:`~dressbot.tasks.glove.report` (``build_section`` for ``dressbot reproduce``). See ``docs/glove.md``.
Submodules are imported on use, so importing this package loads no simulator or planner.
"""
